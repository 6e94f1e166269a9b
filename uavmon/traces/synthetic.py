"""Seeded synthetic tracks, the embedded default data: plains zebras and leopard tortoises.

The paper's ZebraNet and Kalahari tortoise tracks cannot be redistributed, so these
generators stand in for them. They move like the species (from field knowledge, not fitted
to any dataset) and come out as `RawTracks` on WGS84 with real UTC timestamps, so they take
exactly the same projection path as a Movebank CSV.

Both are time-stepped over all animals at once (numpy arrays of n_animals per fix), with
random numbers drawn in blocks of fixes; 1,000 zebras x 90 days of 10-min fixes (13 M fixes)
take a few seconds and hold no per-fix Python objects.

zebra (Equus quagga, Laikipia, June 2005): a landscape of a few water points and grazing
  areas shared by all animals; each animal favours a few of them. Three behaviours on a
  daily rhythm of local solar time: resting (mostly at night and in the midday heat),
  grazing (a slow tortuous walk, ~7 m/min, that stays within its grazing area) and
  travelling (a directed walk at ~55 m/min to a favoured place: to water once a day around
  midday, otherwise to another grazing area). Steps of tens to hundreds of metres per
  10 min, long movement bouts, and returns to the same few places.
tortoise (Stigmochelys pardalis, Jan-Mar 2013): each animal keeps a small home range (a
  mean-reverting walk about its own centre; 95 % radius 150-500 m) and moves only while
  active, in the cooler morning and late-afternoon hours; still otherwise.
Every fix carries GPS error (~4 m per axis), so a resting animal still shows small steps.
"""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np

from uavmon.geo import DEFAULT_ORIGIN, LocalFrame
from uavmon.traces.raw import RawTracks

REST, GRAZE, TRAVEL = 0, 1, 2
GPS_ERROR_M = 4.0  # standard deviation per axis of a fix's position error
_EARTH_RADIUS_M = 6_371_000.0
_BLOCK_FIXES = 256  # fixes whose random numbers are drawn at once
_CONVERT_FIXES = 2_000_000  # fixes converted to WGS84 per pyproj call (bounds peak memory)

ZEBRA_START_S = datetime(2005, 6, 1, tzinfo=timezone.utc).timestamp()
TORTOISE_START_S = datetime(2013, 1, 1, tzinfo=timezone.utc).timestamp()

# zebra: landscape
ZEBRA_WATER_POINTS = 3
ZEBRA_GRAZING_AREAS = 8
ZEBRA_LANDSCAPE_RADIUS_M = 12_000.0
ZEBRA_WATER_RADIUS_M = 800.0  # an animal that has drunk grazes about the water point
ZEBRA_GRAZING_RADIUS_M = (800.0, 2_000.0)  # radius range of a grazing area
# zebra: movement
ZEBRA_GRAZE_SPEED_M_PER_MIN = 7.0
ZEBRA_TRAVEL_SPEED_M_PER_MIN = 55.0
ZEBRA_ARRIVAL_M = 150.0
# zebra: behaviour-switch rates per hour, [from][to] for REST, GRAZE, TRAVEL, by time of day.
# TRAVEL ends on arrival, not by a rate. Local solar hours: night 19-05, morning 05-09,
# midday 09-15 (the trek to water), afternoon 15-19.
_ZEBRA_BLOCK_STARTS_H = (5.0, 9.0, 15.0, 19.0)
_ZEBRA_RATES_PER_H = np.array([
    [[0, 1.5, 0.1], [0.2, 0, 0.25], [0, 0, 0]],  # morning
    [[0, 0.4, 0.3], [0.6, 0, 0.3], [0, 0, 0]],  # midday
    [[0, 1.0, 0.1], [0.2, 0, 0.3], [0, 0, 0]],  # afternoon
    [[0, 0.3, 0.02], [0.8, 0, 0.05], [0, 0, 0]],  # night
])

# tortoise
TORTOISE_RANGE_SPREAD_M = 3_000.0  # home-range centres scatter this far from the origin
TORTOISE_RANGE_SD_M = (60.0, 200.0)  # per-axis standard deviation of a home range
TORTOISE_REVERSION_PER_ACTIVE_H = 0.08  # share of the way back to the centre per active hour
_TORTOISE_WINDOWS_H = ((7.0, 11.0), (15.0, 19.0))  # active windows, local solar time
_TORTOISE_START_RATE_PER_H = (1.5, 0.03)  # inactive -> active, inside / outside a window
_TORTOISE_STOP_RATE_PER_H = (0.5, 3.0)  # active -> inactive, inside / outside a window


def zebra(n_animals: int = 5, days: float = 14.0, fix_interval_min: float = 10.0, seed: int = 0,
          origin: tuple[float, float] = DEFAULT_ORIGIN, start_s: float = ZEBRA_START_S) -> RawTracks:
    """Synthetic plains-zebra tracks (see the module docstring)."""
    rng = np.random.default_rng(seed)
    times, dt_min = _schedule(days, fix_interval_min, start_s)
    water = _scatter(rng, ZEBRA_WATER_POINTS, 0.6 * ZEBRA_LANDSCAPE_RADIUS_M)
    grazing = _scatter(rng, ZEBRA_GRAZING_AREAS, ZEBRA_LANDSCAPE_RADIUS_M)
    grazing_radius = rng.uniform(*ZEBRA_GRAZING_RADIUS_M, ZEBRA_GRAZING_AREAS)
    grazing_pref = np.cumsum(rng.dirichlet(np.full(ZEBRA_GRAZING_AREAS, 0.4), n_animals), axis=1)
    water_pref = np.cumsum(rng.dirichlet(np.full(ZEBRA_WATER_POINTS, 0.7), n_animals), axis=1)

    n = n_animals
    site = _pick(grazing_pref, rng.random(n))
    centre = grazing[site].copy()
    radius = grazing_radius[site].copy()
    pos = centre + rng.normal(0.0, 0.3, (n, 2)) * radius[:, None]
    heading = rng.uniform(-np.pi, np.pi, n)
    mode = np.full(n, REST)
    target = centre.copy()
    target_is_water = np.zeros(n, dtype=bool)
    drunk = np.zeros(n, dtype=bool)
    step_cum = _step_probabilities(_ZEBRA_RATES_PER_H, dt_min / 60.0)
    block = _zebra_blocks(_local_hours(times, origin[1]))
    local_day = np.floor((times / 3600.0 + origin[1] / 15.0) / 24.0)
    new_day = np.r_[True, np.diff(local_day) > 0]  # the daily drink is due again
    east = np.empty((len(times), n))
    north = np.empty((len(times), n))
    graze_mean = ZEBRA_GRAZE_SPEED_M_PER_MIN * dt_min
    travel_mean = ZEBRA_TRAVEL_SPEED_M_PER_MIN * dt_min
    for first in range(0, len(times), _BLOCK_FIXES):
        count = min(_BLOCK_FIXES, len(times) - first)
        u_mode, u_pick = rng.random((count, n)), rng.random((count, n))
        turn = rng.normal(0.0, 1.0, (count, n))
        graze_len = rng.gamma(1.5, graze_mean / 1.5, (count, n))
        travel_len = rng.gamma(6.0, travel_mean / 6.0, (count, n))
        noise = rng.normal(0.0, GPS_ERROR_M, (count, n, 2))
        for k in range(count):
            i = first + k
            drunk &= ~new_day[i]
            was = mode
            mode = _pick(step_cum[block[i]][mode], u_mode[k])
            mode = np.where(was == TRAVEL, TRAVEL, mode)
            starts = (mode == TRAVEL) & (was != TRAVEL)
            if starts.any():
                to_water = starts & (block[i] == 1) & ~drunk
                w = water[_pick(water_pref, u_pick[k])]
                g = grazing[_pick(grazing_pref, u_pick[k])]
                target[starts] = np.where(to_water[:, None], w, g)[starts]
                target_is_water = np.where(starts, to_water, target_is_water)
            to_target = target - pos
            dist_target = np.hypot(to_target[:, 0], to_target[:, 1])
            off_centre = pos - centre
            outside = np.hypot(off_centre[:, 0], off_centre[:, 1]) > radius
            bearing_home = np.arctan2(-off_centre[:, 1], -off_centre[:, 0])
            bearing_target = np.arctan2(to_target[:, 1], to_target[:, 0])
            heading = np.where(mode == TRAVEL, bearing_target + 0.35 * turn[k],
                               np.where(outside, bearing_home + 0.6 * turn[k], heading + turn[k]))
            step = np.where(mode == TRAVEL, np.minimum(travel_len[k, :], dist_target),
                            np.where(mode == GRAZE, graze_len[k], 0.0))
            pos = pos + step[:, None] * np.column_stack((np.cos(heading), np.sin(heading)))
            arrived = (mode == TRAVEL) & (dist_target - step < ZEBRA_ARRIVAL_M)
            if arrived.any():
                mode = np.where(arrived, GRAZE, mode)
                centre[arrived] = target[arrived]
                radius = np.where(arrived, np.where(target_is_water, ZEBRA_WATER_RADIUS_M,
                                                    _radius_of(target, grazing, grazing_radius)), radius)
                drunk |= arrived & target_is_water
            east[i] = pos[:, 0] + noise[k, :, 0]
            north[i] = pos[:, 1] + noise[k, :, 1]
    return _to_raw(east, north, times, _names("zebra", n), origin,
                   f"synthetic zebra (seed {seed}, {n} animals, {days:g} d, {fix_interval_min:g} min)")


def tortoise(n_animals: int = 10, days: float = 90.0, fix_interval_min: float = 60.0, seed: int = 0,
             origin: tuple[float, float] = DEFAULT_ORIGIN, start_s: float = TORTOISE_START_S) -> RawTracks:
    """Synthetic leopard-tortoise tracks (see the module docstring)."""
    rng = np.random.default_rng(seed)
    times, dt_min = _schedule(days, fix_interval_min, start_s)
    n = n_animals
    centre = _scatter(rng, n, TORTOISE_RANGE_SPREAD_M)
    spread = rng.uniform(*TORTOISE_RANGE_SD_M, n)
    keep = (1.0 - TORTOISE_REVERSION_PER_ACTIVE_H) ** (dt_min / 60.0)  # exact OU decay per active fix
    kick = spread * np.sqrt(1.0 - keep**2)
    pos = centre + rng.normal(0.0, 1.0, (n, 2)) * spread[:, None]
    active = np.zeros(n, dtype=bool)
    hours = _local_hours(times, origin[1])
    in_window = np.zeros(len(times), dtype=bool)
    for lo, hi in _TORTOISE_WINDOWS_H:
        in_window |= (hours >= lo) & (hours < hi)
    dt_h = dt_min / 60.0
    p_start = 1.0 - np.exp(-np.array(_TORTOISE_START_RATE_PER_H) * dt_h)
    p_stop = 1.0 - np.exp(-np.array(_TORTOISE_STOP_RATE_PER_H) * dt_h)
    east = np.empty((len(times), n))
    north = np.empty((len(times), n))
    for first in range(0, len(times), _BLOCK_FIXES):
        count = min(_BLOCK_FIXES, len(times) - first)
        u = rng.random((count, n))
        kicks = rng.normal(0.0, 1.0, (count, n, 2))
        noise = rng.normal(0.0, GPS_ERROR_M, (count, n, 2))
        for k in range(count):
            i = first + k
            outside = 0 if in_window[i] else 1
            active = np.where(active, u[k] >= p_stop[outside], u[k] < p_start[outside])
            moved = centre + keep * (pos - centre) + kick[:, None] * kicks[k]
            pos = np.where(active[:, None], moved, pos)
            east[i] = pos[:, 0] + noise[k, :, 0]
            north[i] = pos[:, 1] + noise[k, :, 1]
    return _to_raw(east, north, times, _names("tortoise", n), origin,
                   f"synthetic tortoise (seed {seed}, {n} animals, {days:g} d, {fix_interval_min:g} min)")


def _schedule(days: float, fix_interval_min: float, start_s: float) -> tuple[np.ndarray, float]:
    """Fix times (Unix s) every `fix_interval_min` over `days`, and the interval in minutes."""
    if not (fix_interval_min > 0 and days > 0):
        raise ValueError(f"days and fix interval must be positive, got {days} d, {fix_interval_min} min")
    count = max(1, int(np.floor(days * 1440.0 / fix_interval_min + 1e-9)))
    return start_s + np.arange(count) * fix_interval_min * 60.0, float(fix_interval_min)


def _local_hours(times_s: np.ndarray, lon_deg: float) -> np.ndarray:
    """Local mean solar hour of day (0-24) at a longitude: what an animal's day follows."""
    return np.mod(times_s / 3600.0 + lon_deg / 15.0, 24.0)


def _zebra_blocks(hours: np.ndarray) -> np.ndarray:
    """Time-of-day block per fix: 0 morning, 1 midday, 2 afternoon, 3 night."""
    return np.mod(np.searchsorted(_ZEBRA_BLOCK_STARTS_H, hours, side="right") - 1, 4)


def _step_probabilities(rates_per_h: np.ndarray, dt_h: float) -> np.ndarray:
    """Cumulative per-fix switch probabilities [block][from][to] from rates per hour."""
    total = rates_per_h.sum(axis=2, keepdims=True)
    leave = 1.0 - np.exp(-total * dt_h)
    share = np.divide(rates_per_h, total, out=np.zeros_like(rates_per_h), where=total > 0)
    probs = leave * share
    stay = 1.0 - probs.sum(axis=2)
    states = stay.shape[1]
    probs[:, np.arange(states), np.arange(states)] = stay
    return np.cumsum(probs, axis=2)


def _pick(cumulative: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Per row, the index drawn by uniform `u` from cumulative probabilities (n, k)."""
    return np.minimum((u[:, None] > cumulative).sum(axis=1), cumulative.shape[1] - 1)


def _scatter(rng: np.random.Generator, count: int, radius_m: float) -> np.ndarray:
    """`count` points uniform over a disc of `radius_m` around the origin, (count, 2) metres."""
    r = radius_m * np.sqrt(rng.random(count))
    a = rng.uniform(-np.pi, np.pi, count)
    return np.column_stack((r * np.cos(a), r * np.sin(a)))


def _radius_of(points: np.ndarray, sites: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The radius of the site each point sits on (the nearest one)."""
    d = np.hypot(points[:, None, 0] - sites[None, :, 0], points[:, None, 1] - sites[None, :, 1])
    return radii[np.argmin(d, axis=1)]


def _names(species: str, count: int) -> list[str]:
    width = max(2, len(str(count)))
    return [f"{species}-{i + 1:0{width}d}" for i in range(count)]


def _to_raw(east: np.ndarray, north: np.ndarray, times: np.ndarray, names: list[str],
            origin: tuple[float, float], source: str) -> RawTracks:
    """(fixes, animals) ENU arrays -> animal-major WGS84 `RawTracks`, converted in chunks.

    Ground points are given to pyproj with their height on the sphere below the tangent
    plane, which places them within centimetres of the ellipsoid over tens of kilometres
    (far below GPS error) at the cost of one transform instead of the iterated inverse.
    """
    steps, n = east.shape
    frame = LocalFrame(*origin)
    lat = np.empty(steps * n)
    lon = np.empty(steps * n)
    per_chunk = max(1, _CONVERT_FIXES // steps)
    for a0 in range(0, n, per_chunk):
        a1 = min(n, a0 + per_chunk)
        e = east[:, a0:a1].T.ravel()
        nn = north[:, a0:a1].T.ravel()
        up = -(e * e + nn * nn) / (2.0 * _EARTH_RADIUS_M)
        la, lo, _ = frame.to_wgs84(e, nn, up)
        lat[a0 * steps:a1 * steps] = la
        lon[a0 * steps:a1 * steps] = lo
    animal = np.repeat(np.arange(n, dtype=np.int32), steps)
    return RawTracks(animal, np.tile(times, n), lat, lon, names, source, {})
