"""The local frame: WGS84 <-> local ENU metres around the network origin (pyproj)."""

from uavmon.geo.frame import LocalFrame, parse_latlon

__all__ = ["LocalFrame", "parse_latlon"]
