"""The local frame: WGS84 <-> local ENU metres around the network origin (pyproj)."""

from uavmon.geo.frame import DEFAULT_ORIGIN, LocalFrame, parse_latlon

__all__ = ["DEFAULT_ORIGIN", "LocalFrame", "parse_latlon"]
