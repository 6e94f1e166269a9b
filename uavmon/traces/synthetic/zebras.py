"""Synthetic plains zebras (Equus quagga; Laikipia, Kenya, June 2005 like ZebraNet).

A landscape of a few water points and grazing areas shared by all animals; each animal
favours a few of them. Three behaviours on a daily rhythm of local solar time:
- resting, mostly at night and in the midday heat once it has drunk;
- grazing, a slow tortuous walk (~7 m/min) that turns back into its grazing area;
- travelling, a directed walk (~55 m/min) to a favoured place: to water once a day around
  midday, otherwise to another grazing area. A trek ends on arrival.
This gives steps of tens to hundreds of metres per 10 min, long movement bouts, daily
distances of ~12-20 km, and returns to the same few places.
"""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np

from uavmon.geo import DEFAULT_ORIGIN
from uavmon.traces.raw import RawTracks
from uavmon.traces.synthetic.common import (
    BLOCK_FIXES,
    add_gps_error,
    local_hours,
    names,
    pick,
    scatter,
    schedule,
    switch_probabilities,
    to_raw,
)

ZEBRA_START_S = datetime(2005, 6, 1, tzinfo=timezone.utc).timestamp()
REST, GRAZE, TRAVEL = 0, 1, 2

WATER_POINTS = 3
GRAZING_AREAS = 8
LANDSCAPE_RADIUS_M = 8_000.0  # grazing areas lie within this of the origin, water within half
WATER_RADIUS_M = 800.0  # an animal that has drunk grazes about the water point
GRAZING_RADIUS_M = (800.0, 2_000.0)  # radius range of a grazing area
GRAZE_SPEED_M_PER_MIN = 7.0
TRAVEL_SPEED_M_PER_MIN = 55.0
ARRIVAL_M = 150.0
TURN_SD_RAD = {GRAZE: 1.0, TRAVEL: 0.35, "back into the area": 0.6}  # heading noise per fix

# Behaviour-switch rates per hour [from][to] (REST, GRAZE, TRAVEL) by time of day; TRAVEL
# ends on arrival, not by a rate. Local solar hours: morning 05-09, midday 09-15 (the trek to
# water, or rest in the heat once drunk), afternoon 15-19, night 19-05.
_TINY, _ZERO = np.float32(1e-6), np.float32(0.0)
_BLOCK_STARTS_H = (5.0, 9.0, 15.0, 19.0)
_MIDDAY, _MIDDAY_DRUNK = 1, 4
_RATES_PER_H = np.array([
    [[0, 1.5, 0.05], [0.2, 0, 0.12], [0, 0, 0]],  # morning
    [[0, 0.4, 0.4], [0.5, 0, 0.4], [0, 0, 0]],  # midday, not yet drunk today
    [[0, 1.0, 0.05], [0.2, 0, 0.15], [0, 0, 0]],  # afternoon
    [[0, 0.5, 0.0], [0.6, 0, 0.02], [0, 0, 0]],  # night
    [[0, 0.3, 0.02], [0.6, 0, 0.1], [0, 0, 0]],  # midday, drunk
])


def zebra(n_animals: int = 5, days: float = 14.0, fix_interval_min: float = 10.0, seed: int = 0,
          origin: tuple[float, float] = DEFAULT_ORIGIN, start_s: float = ZEBRA_START_S) -> RawTracks:
    """Synthetic plains-zebra tracks (see the module docstring); same seed, same tracks."""
    rng = np.random.default_rng(seed)
    times = schedule(days, fix_interval_min, start_s)
    n = n_animals
    places = np.r_[scatter(rng, WATER_POINTS, 0.5 * LANDSCAPE_RADIUS_M),
                   scatter(rng, GRAZING_AREAS, LANDSCAPE_RADIUS_M)]  # water points first
    place_radius = np.r_[np.full(WATER_POINTS, WATER_RADIUS_M), rng.uniform(*GRAZING_RADIUS_M, GRAZING_AREAS)]
    grazing_pref = np.cumsum(rng.dirichlet(np.full(GRAZING_AREAS, 0.4), n), axis=1)
    water_pref = np.cumsum(rng.dirichlet(np.full(WATER_POINTS, 0.7), n), axis=1)

    site = WATER_POINTS + pick(grazing_pref, rng.random(n))  # the place each animal is at
    target = site.copy()  # the place it travels to
    # The walk runs in single precision (twice the speed; ~1 mm at 10 km, far below GPS error).
    places, place_radius = places.astype(np.complex64), place_radius.astype(np.float32)
    site_z, site_r = places[site], place_radius[site]
    target_z = site_z.copy()
    z = site_z + 0.3 * site_r * (rng.standard_normal(n) + 1j * rng.standard_normal(n)).astype(np.complex64)
    heading = np.exp(1j * rng.uniform(-np.pi, np.pi, n)).astype(np.complex64)  # unit vector
    mode = np.full(n, REST)
    drunk = np.zeros(n, dtype=bool)

    cum = np.cumsum(switch_probabilities(_RATES_PER_H, fix_interval_min / 60.0), axis=-1)
    block = np.mod(np.searchsorted(_BLOCK_STARTS_H, local_hours(times, origin[1]), side="right") - 1, 4)
    local_day = np.floor((times / 3600.0 + origin[1] / 15.0) / 24.0)
    new_day = np.r_[True, np.diff(local_day) > 0]  # the daily drink is due again
    turn_sd = np.array([0.0, TURN_SD_RAD[GRAZE], TURN_SD_RAD[TRAVEL]], dtype=np.float32)
    positions = np.empty((len(times), n), dtype=np.complex64)
    for first in range(0, len(times), BLOCK_FIXES):
        count = min(BLOCK_FIXES, len(times) - first)
        u_mode = rng.random((count, n))
        turn = rng.standard_normal((count, n), dtype=np.float32)
        # One gamma(2) draw (mean 2) sets the step in either moving mode: grazing steps vary
        # widely (cv 0.7), travel steps are regular (cv 0.35).
        spurt = rng.standard_gamma(2.0, (count, n), dtype=np.float32)
        graze_step = np.float32(0.5 * GRAZE_SPEED_M_PER_MIN * fix_interval_min) * spurt
        travel_step = np.float32(TRAVEL_SPEED_M_PER_MIN * fix_interval_min) * (0.5 + 0.25 * spurt)
        for k in range(count):
            i = first + k
            if new_day[i]:
                drunk[:] = False
            midday = block[i] == _MIDDAY
            was_travelling = mode == TRAVEL
            if midday:
                row = cum[np.where(drunk, _MIDDAY_DRUNK, _MIDDAY), mode]
                above_rest, above_graze = row[:, 0], row[:, 1]
            else:
                above_rest, above_graze = cum[block[i], :, 0][mode], cum[block[i], :, 1][mode]
            mode = (u_mode[k] > above_rest).astype(np.int64) + (u_mode[k] > above_graze)
            mode[was_travelling] = TRAVEL
            starts = np.flatnonzero((mode == TRAVEL) & ~was_travelling)
            if len(starts):
                u = rng.random(len(starts))
                to_water = ~drunk[starts] if midday else np.zeros(len(starts), dtype=bool)
                target[starts] = np.where(to_water, pick(water_pref[starts], u),
                                          WATER_POINTS + pick(grazing_pref[starts], u))
                target_z[starts] = places[target[starts]]
            travelling = mode == TRAVEL
            # Head for the target when travelling, back into the area when grazing has taken
            # the animal out of it, else on as before; then turn by a random angle.
            to_target = target_z - z
            dist = np.abs(to_target)
            off = z - site_z
            off_r = np.abs(off)
            outside = off_r > site_r
            base = np.where(travelling, to_target / np.maximum(dist, _TINY),
                            np.where(outside, -off / np.maximum(off_r, _TINY), heading))
            sd = np.where(outside & ~travelling, np.float32(TURN_SD_RAD["back into the area"]), turn_sd[mode])
            angle = turn[k] * sd
            heading = base * (np.cos(angle) + 1j * np.sin(angle))
            step = np.where(travelling, np.minimum(travel_step[k], dist),
                            np.where(mode == GRAZE, graze_step[k], _ZERO))
            z = z + step * heading
            arrived = np.flatnonzero(travelling & (dist - step < ARRIVAL_M))
            if len(arrived):
                mode[arrived] = GRAZE
                site[arrived] = target[arrived]
                site_z[arrived], site_r[arrived] = target_z[arrived], place_radius[site[arrived]]
                drunk[arrived] |= target[arrived] < WATER_POINTS
            positions[i] = z
        add_gps_error(rng, positions[first:first + count])
    return to_raw(positions, times, names("zebra", n), origin,
                  f"synthetic zebra (seed {seed}, {n} animals, {days:g} d, {fix_interval_min:g} min)")
