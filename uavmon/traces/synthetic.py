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
_CONVERT_FIXES = 250_000  # fixes converted to WGS84 per pyproj call (bounds peak memory)

ZEBRA_START_S = datetime(2005, 6, 1, tzinfo=timezone.utc).timestamp()
TORTOISE_START_S = datetime(2013, 1, 1, tzinfo=timezone.utc).timestamp()

# zebra: landscape
ZEBRA_WATER_POINTS = 3
ZEBRA_GRAZING_AREAS = 8
ZEBRA_LANDSCAPE_RADIUS_M = 8_000.0
ZEBRA_WATER_RADIUS_M = 800.0  # an animal that has drunk grazes about the water point
ZEBRA_GRAZING_RADIUS_M = (800.0, 2_000.0)  # radius range of a grazing area
# zebra: movement
ZEBRA_GRAZE_SPEED_M_PER_MIN = 7.0
ZEBRA_TRAVEL_SPEED_M_PER_MIN = 55.0
ZEBRA_ARRIVAL_M = 150.0
# zebra: behaviour-switch rates per hour, [from][to] for REST, GRAZE, TRAVEL, by time of day.
# TRAVEL ends on arrival, not by a rate. Local solar hours: night 19-05, morning 05-09,
# midday 09-15 (the trek to water, or rest in the heat once drunk), afternoon 15-19.
_ZEBRA_BLOCK_STARTS_H = (5.0, 9.0, 15.0, 19.0)
_ZEBRA_MIDDAY, _ZEBRA_MIDDAY_DRUNK = 1, 4
_ZEBRA_RATES_PER_H = np.array([
    [[0, 1.5, 0.05], [0.2, 0, 0.12], [0, 0, 0]],  # morning
    [[0, 0.4, 0.4], [0.5, 0, 0.4], [0, 0, 0]],  # midday, not yet drunk today
    [[0, 1.0, 0.05], [0.2, 0, 0.15], [0, 0, 0]],  # afternoon
    [[0, 0.5, 0.0], [0.6, 0, 0.02], [0, 0, 0]],  # night
    [[0, 0.3, 0.02], [0.6, 0, 0.1], [0, 0, 0]],  # midday, drunk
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
    n = n_animals
    # Places: water points first, then grazing areas; each animal favours a few of each.
    places = np.vstack((_scatter(rng, ZEBRA_WATER_POINTS, 0.5 * ZEBRA_LANDSCAPE_RADIUS_M),
                        _scatter(rng, ZEBRA_GRAZING_AREAS, ZEBRA_LANDSCAPE_RADIUS_M)))
    place_r2 = np.r_[np.full(ZEBRA_WATER_POINTS, ZEBRA_WATER_RADIUS_M),
                     rng.uniform(*ZEBRA_GRAZING_RADIUS_M, ZEBRA_GRAZING_AREAS)] ** 2
    grazing_pref = np.cumsum(rng.dirichlet(np.full(ZEBRA_GRAZING_AREAS, 0.4), n), axis=1)
    water_pref = np.cumsum(rng.dirichlet(np.full(ZEBRA_WATER_POINTS, 0.7), n), axis=1)

    site = ZEBRA_WATER_POINTS + _pick(grazing_pref, rng.random(n))  # the place it is at
    target = site.copy()  # the place it travels to
    spread = 0.3 * np.sqrt(place_r2[site])
    x = places[site, 0] + rng.normal(0.0, 1.0, n) * spread
    y = places[site, 1] + rng.normal(0.0, 1.0, n) * spread
    site_x, site_y, site_r2 = places[site, 0], places[site, 1], place_r2[site]
    target_x, target_y = site_x.copy(), site_y.copy()
    heading = rng.uniform(-np.pi, np.pi, n)
    dir_x, dir_y = np.cos(heading), np.sin(heading)
    mode = np.full(n, REST)
    drunk = np.zeros(n, dtype=bool)

    step_cum = _step_probabilities(_ZEBRA_RATES_PER_H, dt_min / 60.0)
    block = _zebra_blocks(_local_hours(times, origin[1]))
    local_day = np.floor((times / 3600.0 + origin[1] / 15.0) / 24.0)
    new_day = np.r_[True, np.diff(local_day) > 0]  # the daily drink is due again
    east = np.empty((len(times), n), dtype=np.float32)
    north = np.empty((len(times), n), dtype=np.float32)
    graze_mean = ZEBRA_GRAZE_SPEED_M_PER_MIN * dt_min
    travel_mean = ZEBRA_TRAVEL_SPEED_M_PER_MIN * dt_min
    turn_sd = np.array([0.0, 1.0, 0.35])  # heading noise per mode (rad); grazing off-area: 0.6
    for first in range(0, len(times), _BLOCK_FIXES):
        count = min(_BLOCK_FIXES, len(times) - first)
        u_mode = rng.random((count, n))
        turn = rng.standard_normal((count, n))
        # One gamma(2) draw (mean 2) sets the step in either moving mode: grazing steps
        # vary widely (cv 0.7), travel steps are regular (cv 0.35).
        spurt = rng.standard_gamma(2.0, (count, n))
        graze_step = (0.5 * graze_mean) * spurt
        travel_step = travel_mean * (0.5 + 0.25 * spurt)
        for k in range(count):
            i = first + k
            if new_day[i]:
                drunk[:] = False
            travelling = mode == TRAVEL
            if block[i] == _ZEBRA_MIDDAY:
                cum = step_cum[np.where(drunk, _ZEBRA_MIDDAY_DRUNK, _ZEBRA_MIDDAY), mode]
                below_1, below_2 = cum[:, 0], cum[:, 1]
            else:
                below_1, below_2 = step_cum[block[i], :, 0][mode], step_cum[block[i], :, 1][mode]
            mode = (u_mode[k] > below_1).astype(np.int64) + (u_mode[k] > below_2)
            mode[travelling] = TRAVEL  # a trek ends on arrival only
            starts = np.flatnonzero((mode == TRAVEL) & ~travelling)
            if len(starts):
                u = rng.random(len(starts))
                to_water = ~drunk[starts] if block[i] == _ZEBRA_MIDDAY else np.zeros(len(starts), bool)
                target[starts] = np.where(to_water, _pick(water_pref[starts], u),
                                          ZEBRA_WATER_POINTS + _pick(grazing_pref[starts], u))
                target_x[starts], target_y[starts] = places[target[starts]].T
            travelling = mode == TRAVEL
            # Direction: to the target when travelling, back into the place when grazing has
            # wandered out of it, else the previous heading; then turned by a random angle.
            to_x, to_y = target_x - x, target_y - y
            dist = np.sqrt(to_x * to_x + to_y * to_y)
            off_x, off_y = x - site_x, y - site_y
            off2 = off_x * off_x + off_y * off_y
            outside = off2 > site_r2
            inv_off = 1.0 / np.sqrt(np.maximum(off2, 1e-12))
            inv_dist = 1.0 / np.maximum(dist, 1e-9)
            base_x = np.where(travelling, to_x * inv_dist, np.where(outside, -off_x * inv_off, dir_x))
            base_y = np.where(travelling, to_y * inv_dist, np.where(outside, -off_y * inv_off, dir_y))
            angle = turn[k] * np.where(outside & ~travelling, 0.6, turn_sd[mode])
            c, s = np.cos(angle), np.sin(angle)
            dir_x, dir_y = base_x * c - base_y * s, base_x * s + base_y * c
            step = np.where(travelling, np.minimum(travel_step[k], dist),
                            np.where(mode == GRAZE, graze_step[k], 0.0))
            x = x + step * dir_x
            y = y + step * dir_y
            arrived = np.flatnonzero(travelling & (dist - step < ZEBRA_ARRIVAL_M))
            if len(arrived):
                mode[arrived] = GRAZE
                site[arrived] = target[arrived]
                site_x[arrived], site_y[arrived] = target_x[arrived], target_y[arrived]
                site_r2[arrived] = place_r2[site[arrived]]
                drunk[arrived] |= target[arrived] < ZEBRA_WATER_POINTS
            east[i] = x
            north[i] = y
        _add_gps_error(rng, east[first:first + count], north[first:first + count])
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
    east = np.empty((len(times), n), dtype=np.float32)
    north = np.empty((len(times), n), dtype=np.float32)
    for first in range(0, len(times), _BLOCK_FIXES):
        count = min(_BLOCK_FIXES, len(times) - first)
        u = rng.random((count, n))
        kicks = rng.standard_normal((count, n, 2))
        for k in range(count):
            i = first + k
            outside = 0 if in_window[i] else 1
            active = np.where(active, u[k] >= p_stop[outside], u[k] < p_start[outside])
            moved = centre + keep * (pos - centre) + kick[:, None] * kicks[k]
            pos = np.where(active[:, None], moved, pos)
            east[i] = pos[:, 0]
            north[i] = pos[:, 1]
        _add_gps_error(rng, east[first:first + count], north[first:first + count])
    return _to_raw(east, north, times, _names("tortoise", n), origin,
                   f"synthetic tortoise (seed {seed}, {n} animals, {days:g} d, {fix_interval_min:g} min)")


def _schedule(days: float, fix_interval_min: float, start_s: float) -> tuple[np.ndarray, float]:
    """Fix times (Unix s) every `fix_interval_min` over `days`, and the interval in minutes."""
    if not (fix_interval_min > 0 and days > 0):
        raise ValueError(f"days and fix interval must be positive, got {days} d, {fix_interval_min} min")
    count = max(1, int(np.floor(days * 1440.0 / fix_interval_min + 1e-9)))
    return start_s + np.arange(count) * fix_interval_min * 60.0, float(fix_interval_min)


def _add_gps_error(rng: np.random.Generator, east: np.ndarray, north: np.ndarray) -> None:
    """Add each fix's position error (independent normal per axis) in place."""
    east += rng.normal(0.0, GPS_ERROR_M, east.shape).astype(east.dtype)
    north += rng.normal(0.0, GPS_ERROR_M, north.shape).astype(north.dtype)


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
        e = np.ascontiguousarray(east[:, a0:a1].T, dtype=np.float64).reshape(-1)
        nn = np.ascontiguousarray(north[:, a0:a1].T, dtype=np.float64).reshape(-1)
        up = -(e * e + nn * nn) / (2.0 * _EARTH_RADIUS_M)
        lat[a0 * steps:a1 * steps], lon[a0 * steps:a1 * steps], _ = frame.to_wgs84(e, nn, up)
    animal = np.empty((n, steps), dtype=np.int32)
    animal[:] = np.arange(n, dtype=np.int32)[:, None]
    time_s = np.empty((n, steps))
    time_s[:] = times
    return RawTracks(animal.reshape(-1), time_s.reshape(-1), lat, lon, names, source, {})
