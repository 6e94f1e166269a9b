"""The local frame: WGS84 <-> local ENU metres around the network origin (pyproj)."""

from uavmon.geo.frame import DEFAULT_ORIGIN, LocalFrame, parse_latlon
from uavmon.geo.network import NetworkArea
from uavmon.model.grid import START_CELL

__all__ = ["DEFAULT_ORIGIN", "START_CELL", "LocalFrame", "NetworkArea", "parse_latlon"]
