"""Mission items and mission files (.waypoints, QGroundControl .plan, GeoJSON, KML)."""

from uavmon.mission.files import FORMATS, format_of, lost_parts, read_mission, write_mission
from uavmon.mission.items import MissionItem, MissionType
from uavmon.mission.mission import CellOutline, Home, Mission

__all__ = ["FORMATS", "CellOutline", "Home", "Mission", "MissionItem", "MissionType", "format_of",
           "lost_parts", "read_mission", "write_mission"]
