"""What both generators share: the fix schedule, local time, GPS error, WGS84 output."""

from __future__ import annotations

import numpy as np

from uavmon.geo import LocalFrame
from uavmon.traces.raw import RawTracks

GPS_ERROR_M = 4.0  # standard deviation per axis of a fix's position error
BLOCK_FIXES = 256  # fixes whose random numbers are drawn at once
_CONVERT_FIXES = 250_000  # fixes per pyproj call: small temporaries, few page faults
_EARTH_RADIUS_M = 6_371_000.0


def schedule(days: float, fix_interval_min: float, start_s: float) -> np.ndarray:
    """Fix times (Unix s) every `fix_interval_min` from `start_s` over `days`."""
    if not (fix_interval_min > 0 and days > 0):
        raise ValueError(f"days and fix interval must be positive, got {days} d, {fix_interval_min} min")
    count = max(1, int(np.floor(days * 1440.0 / fix_interval_min + 1e-9)))
    return start_s + np.arange(count) * fix_interval_min * 60.0


def local_hours(times_s: np.ndarray, lon_deg: float) -> np.ndarray:
    """Local mean solar hour of day (0-24) at a longitude: what an animal's day follows."""
    return np.mod(times_s / 3600.0 + lon_deg / 15.0, 24.0)


def switch_probabilities(rates_per_h: np.ndarray, dt_h: float) -> np.ndarray:
    """Per-fix probabilities [..., from, to] of a continuous-time chain's rates per hour.

    The diagonal holds the chance to stay; each row sums to 1 whatever the fix interval.
    """
    total = rates_per_h.sum(axis=-1, keepdims=True)
    leave = 1.0 - np.exp(-total * dt_h)
    share = np.divide(rates_per_h, total, out=np.zeros_like(rates_per_h), where=total > 0)
    probs = leave * share
    states = probs.shape[-1]
    probs[..., np.arange(states), np.arange(states)] = 1.0 - probs.sum(axis=-1)
    return probs


def pick(cumulative: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Per row, the index that uniform `u` draws from cumulative probabilities (n, k)."""
    return np.minimum((u[:, None] > cumulative).sum(axis=1), cumulative.shape[1] - 1)


def scatter(rng: np.random.Generator, count: int, radius_m: float) -> np.ndarray:
    """`count` points uniform over a disc of `radius_m` about the origin (complex metres)."""
    return radius_m * np.sqrt(rng.random(count)) * np.exp(1j * rng.uniform(-np.pi, np.pi, count))


def add_gps_error(rng: np.random.Generator, positions: np.ndarray) -> None:
    """Add each fix's position error (independent normal per axis) in place."""
    positions.real += rng.normal(0.0, GPS_ERROR_M, positions.shape)
    positions.imag += rng.normal(0.0, GPS_ERROR_M, positions.shape)


def names(species: str, count: int) -> list[str]:
    width = max(2, len(str(count)))
    return [f"{species}-{i + 1:0{width}d}" for i in range(count)]


def to_raw(positions: np.ndarray, times: np.ndarray, animal_names: list[str],
           origin: tuple[float, float], source: str) -> RawTracks:
    """(fixes, animals) complex ENU metres about `origin` -> animal-major WGS84 `RawTracks`.

    Ground points go to pyproj with their height on the sphere below the tangent plane,
    which puts them within centimetres of the ellipsoid over tens of kilometres (far below
    GPS error) in one transform instead of the iterated inverse.
    """
    steps, n = positions.shape
    frame = LocalFrame(*origin)
    lat = np.empty(steps * n)
    lon = np.empty(steps * n)
    per_chunk = max(1, _CONVERT_FIXES // steps)
    for a0 in range(0, n, per_chunk):
        a1 = min(n, a0 + per_chunk)
        chunk = np.ascontiguousarray(positions[:, a0:a1].T, dtype=np.complex128).reshape(-1)
        east, north = chunk.real, chunk.imag
        up = -(east * east + north * north) / (2.0 * _EARTH_RADIUS_M)
        lat[a0 * steps:a1 * steps], lon[a0 * steps:a1 * steps], _ = frame.to_wgs84(east, north, up)
    animal = np.empty((n, steps), dtype=np.int32)
    animal[:] = np.arange(n, dtype=np.int32)[:, None]
    time_s = np.empty((n, steps))
    time_s[:] = times
    return RawTracks(animal.reshape(-1), time_s.reshape(-1), lat, lon, animal_names, source, {})
