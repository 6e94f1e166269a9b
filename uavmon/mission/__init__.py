"""Mission items and mission files (.waypoints, QGroundControl .plan, GeoJSON, KML)."""

from uavmon.mission.items import MissionItem, MissionType

__all__ = ["MissionItem", "MissionType"]
