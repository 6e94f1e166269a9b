"""Synthetic leopard tortoises (Stigmochelys pardalis; Jan-Mar 2013 like the paper's).

Each animal keeps a small, stable home range: a mean-reverting (Ornstein-Uhlenbeck) walk
about its own centre, 95 % of fixes within ~150-500 m of it. It moves only while active,
in the cooler morning and late-afternoon hours (an on/off chain per animal, so bouts last
hours), and is still otherwise: mostly short steps, a few hundred metres a day.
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
    scatter,
    schedule,
    to_raw,
)

TORTOISE_START_S = datetime(2013, 1, 1, tzinfo=timezone.utc).timestamp()
RANGE_SPREAD_M = 3_000.0  # home-range centres scatter this far from the origin
RANGE_SD_M = (60.0, 200.0)  # per-axis standard deviation of a home range
REVERSION_PER_ACTIVE_H = 0.08  # share of the way back to the centre per active hour
ACTIVE_WINDOWS_H = ((7.0, 11.0), (15.0, 19.0))  # local solar time
START_RATE_PER_H = (1.5, 0.03)  # still -> active, inside / outside an active window
STOP_RATE_PER_H = (0.5, 3.0)  # active -> still, inside / outside an active window


def tortoise(n_animals: int = 10, days: float = 90.0, fix_interval_min: float = 60.0, seed: int = 0,
             origin: tuple[float, float] = DEFAULT_ORIGIN, start_s: float = TORTOISE_START_S) -> RawTracks:
    """Synthetic leopard-tortoise tracks (see the module docstring); same seed, same tracks."""
    rng = np.random.default_rng(seed)
    times = schedule(days, fix_interval_min, start_s)
    n = n_animals
    centre = scatter(rng, n, RANGE_SPREAD_M)
    spread = rng.uniform(*RANGE_SD_M, n)
    dt_h = fix_interval_min / 60.0
    keep = (1.0 - REVERSION_PER_ACTIVE_H) ** dt_h  # exact OU decay over one active fix
    kick = spread * np.sqrt(1.0 - keep**2)  # keeps the stationary spread whatever dt
    z = centre + spread * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    active = np.zeros(n, dtype=bool)
    hours = local_hours(times, origin[1])
    outside_window = np.ones(len(times), dtype=np.int64)
    for lo, hi in ACTIVE_WINDOWS_H:
        outside_window[(hours >= lo) & (hours < hi)] = 0
    p_start = 1.0 - np.exp(-np.array(START_RATE_PER_H) * dt_h)
    p_stop = 1.0 - np.exp(-np.array(STOP_RATE_PER_H) * dt_h)
    positions = np.empty((len(times), n), dtype=np.complex64)
    for first in range(0, len(times), BLOCK_FIXES):
        count = min(BLOCK_FIXES, len(times) - first)
        u = rng.random((count, n))
        kicks = rng.standard_normal((count, n)) + 1j * rng.standard_normal((count, n))
        for k in range(count):
            w = outside_window[first + k]
            active = np.where(active, u[k] >= p_stop[w], u[k] < p_start[w])
            z = np.where(active, centre + keep * (z - centre) + kick * kicks[k], z)
            positions[first + k] = z
        add_gps_error(rng, positions[first:first + count])
    return to_raw(positions, times, names("tortoise", n), origin,
                  f"synthetic tortoise (seed {seed}, {n} animals, {days:g} d, {fix_interval_min:g} min)")
