"""Distances on the WGS84 ellipsoid (pyproj's Geod), for mission summaries.

A mission file's waypoints may come from anywhere, not only from our grid, so their path
length is measured along geodesics rather than in one network's local frame.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from pyproj import Geod


@lru_cache(maxsize=1)
def _wgs84() -> Geod:
    return Geod(ellps="WGS84")


def path_length_m(lat: ArrayLike, lon: ArrayLike) -> float:
    """Ground length in metres of the polyline through the (lat, lon) points, in order."""
    lat_a = np.asarray(lat, dtype=float)
    lon_a = np.asarray(lon, dtype=float)
    if lat_a.size < 2:
        return 0.0
    _, _, dist = _wgs84().inv(lon_a[:-1], lat_a[:-1], lon_a[1:], lat_a[1:])
    return float(np.sum(dist))
