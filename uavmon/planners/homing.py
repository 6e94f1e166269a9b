"""The way home on a low battery, for a planner that plans its own returns.

The plain safety layer flies straight home when the next leg would eat into the reserve,
and after the swap flies the leg it interrupted, however stale by then. A planner with a
model of the buffers can do better on both ends: on the way home it stops at the heads
worth a stop that it can still afford (each stop checked by `FlightEnergy.affordable`, so
the reserve holds), and after take-off it plans afresh from home, to where the value is.

`homeward_step` picks the stop: among the affordable cells, the one whose expected worth on
arrival is highest per second the stop adds to the trip home; `LAND` when none is worth
`min_worth` (or none is affordable).
"""

from __future__ import annotations

import numpy as np

from uavmon.model.energy import FlightEnergy
from uavmon.planners.base import LAND
from uavmon.planners.lookahead import BufferModel

HOMING_MIN_WORTH = 0.5  # a head is worth a stop on the way home if it holds this many IRs' worth


def homeward_step(energy: FlightEnergy, cell: int, now_s: float, left_wh: float, heading: float | None,
                  model: BufferModel, last_visit_s: np.ndarray, min_worth: float) -> int:
    """The next stop on the way home, or LAND (fly home and land now)."""
    speed = energy.params.speed_mps
    distances = energy.grid.distances
    home = energy.home
    direct_s = distances[cell, home] / speed
    best, best_rate = LAND, 0.0
    for target in range(energy.grid.n_cells):
        if target == cell or not energy.affordable(left_wh, cell, target, heading):
            continue
        rounds = energy.leg(cell, target, heading)[1]
        arrive = now_s + rounds * energy.params.round_s
        worth = float(model.held(np.array([target]), last_visit_s[[target]], np.array([arrive]))[0])
        if worth < min_worth:
            continue
        extra_s = rounds * energy.params.round_s + distances[target, home] / speed - direct_s
        rate = worth / max(extra_s, 1.0)
        if rate > best_rate:
            best, best_rate = target, rate
    return best
