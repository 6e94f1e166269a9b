"""WGS84 <-> local East-North-Up metres, through pyproj's topocentric conversion.

This is the only module that converts coordinates. The network's 2-D plan (cells, tracks,
the UAV's path) lives on the ground: a 2-D point (east, north) means the point on the
ellipsoid at the origin's height whose topocentric E, N are those values. The inverse solves
for the matching U (the ground drops below the tangent plane with distance, about 196 m at
50 km), so a 2-D round trip is exact to well under a millimetre across a 100 km network.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike
from pyproj import Transformer

from uavmon.errors import BadInput

# The network's default centre: Mpala Research Centre near Nanyuki, Kenya, where ZebraNet
# collared its zebras (the paper's first dataset).
DEFAULT_ORIGIN: tuple[float, float] = (0.2930, 36.8990)


@dataclass(frozen=True)
class LocalFrame:
    """A local ENU frame with its origin at (lat0, lon0, h0) on WGS84."""

    lat0: float
    lon0: float
    h0: float = 0.0

    def __post_init__(self) -> None:
        if not (-90.0 <= self.lat0 <= 90.0) or not np.isfinite(self.lat0):
            raise BadInput(f"origin latitude must be within [-90, 90], got {self.lat0}")
        if not (-180.0 <= self.lon0 <= 180.0) or not np.isfinite(self.lon0):
            raise BadInput(f"origin longitude must be within [-180, 180], got {self.lon0}")

    @cached_property
    def _geodetic_to_enu(self) -> Transformer:
        pipeline = (
            "+proj=pipeline +step +proj=axisswap +order=2,1 "
            "+step +proj=unitconvert +xy_in=deg +xy_out=rad "
            "+step +proj=cart +ellps=WGS84 "
            f"+step +proj=topocentric +ellps=WGS84 +lat_0={self.lat0!r} +lon_0={self.lon0!r} +h_0={self.h0!r}"
        )
        return Transformer.from_pipeline(pipeline)

    def to_enu(self, lat: ArrayLike, lon: ArrayLike, h: ArrayLike | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(east, north, up) metres of WGS84 points; `h` ellipsoidal height, default h0."""
        lat_a = np.asarray(lat, dtype=float)
        lon_a = np.asarray(lon, dtype=float)
        h_a = np.full(np.broadcast(lat_a, lon_a).shape, self.h0) if h is None else np.asarray(h, dtype=float)
        e, n, u = self._geodetic_to_enu.transform(lat_a, lon_a, h_a)
        return np.asarray(e), np.asarray(n), np.asarray(u)

    def to_wgs84(self, east: ArrayLike, north: ArrayLike, up: ArrayLike | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lat, lon, h) of ENU points.

        With `up` given this is the exact inverse of `to_enu`. Without it, the points are
        the ground points (ellipsoidal height h0) with those east/north coordinates.
        """
        e = np.asarray(east, dtype=float)
        n = np.asarray(north, dtype=float)
        inverse = self._geodetic_to_enu.transform
        if up is not None:
            lat, lon, h = inverse(e, n, np.asarray(up, dtype=float), direction="INVERSE")
            return np.asarray(lat), np.asarray(lon), np.asarray(h)
        # Start from the sphere's drop below the tangent plane, then correct U by the height
        # error: a step in U changes the height by ~the same step, so three rounds converge
        # to well under a micrometre anywhere in a 100 km network.
        u = -(e * e + n * n) / (2 * 6_371_000.0)
        for _ in range(3):
            lat, lon, h = inverse(e, n, u, direction="INVERSE")
            u = u + (self.h0 - np.asarray(h))
        lat, lon, _ = inverse(e, n, u, direction="INVERSE")
        return np.asarray(lat), np.asarray(lon), np.full(np.broadcast(e, n).shape, self.h0)

    def to_en(self, lat: ArrayLike, lon: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """2-D ground plan (east, north) of WGS84 ground points."""
        e, n, _ = self.to_enu(lat, lon)
        return e, n

    def to_latlon(self, east: ArrayLike, north: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """WGS84 (lat, lon) of 2-D ground-plan points."""
        lat, lon, _ = self.to_wgs84(east, north)
        return lat, lon


def parse_latlon(text: str, option: str = "--origin") -> tuple[float, float]:
    """Parse ``LAT,LON`` in decimal degrees, with range checks and a clear error."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise BadInput(f"{option}: expected LAT,LON in decimal degrees, got {text!r}")
    try:
        lat, lon = float(parts[0]), float(parts[1])
    except ValueError:
        raise BadInput(f"{option}: expected LAT,LON in decimal degrees, got {text!r}") from None
    if not (np.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise BadInput(f"{option}: latitude {parts[0]} is outside [-90, 90]")
    if not (np.isfinite(lon) and -180.0 <= lon <= 180.0):
        raise BadInput(f"{option}: longitude {parts[1]} is outside [-180, 180]")
    return lat, lon
