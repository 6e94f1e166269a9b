"""The local frame: WGS84 <-> local ENU metres around the network origin (pyproj)."""

from uavmon.geo.frame import DEFAULT_ORIGIN, LocalFrame, parse_latlon
from uavmon.geo.network import START_CELL, NetworkArea

__all__ = ["DEFAULT_ORIGIN", "START_CELL", "LocalFrame", "NetworkArea", "parse_latlon"]
