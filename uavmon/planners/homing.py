"""The way home on a low battery, for a planner that plans its own returns.

The plain safety layer flies straight home when the next leg would eat into the reserve,
and after the swap flies the leg it interrupted, however stale by then. A planner with a
model of the buffers can do better on both ends: on the way home it stops at the heads
worth a stop that it can still afford (each stop checked by `FlightEnergy.affordable`, so
the reserve holds), and after take-off it goes back to where the value is: the refused leg
or its fresh plan's first leg, whichever head is expected to hold more per second of flight
(`faster_first_leg`). A fresh plan alone does worse: the lookahead does not see the battery,
and from home it spends a new one on far cells.

`homeward_step` picks the stop: among the affordable cells, the one whose expected worth on
arrival most exceeds what the stop costs the refused leg (whose head keeps losing value
while the swap waits); `LAND` when no stop gains anything (or none is affordable).
"""

from __future__ import annotations

import numpy as np

from uavmon.model.energy import FlightEnergy
from uavmon.planners.base import LAND
from uavmon.planners.lookahead import BufferModel


def homeward_step(energy: FlightEnergy, cell: int, now_s: float, left_wh: float, heading: float | None,
                  model: BufferModel, last_visit_s: np.ndarray, wanted: int, b_per_s: float) -> int:
    """The next stop on the way home, or LAND (fly home and land now).

    The stop must be affordable, and worth more than what the delay costs the leg the
    battery refused (`wanted`): its buffer keeps losing value, at e^(-B t), until the UAV
    is back from the swap."""
    speed = energy.params.speed_mps
    distances = energy.grid.distances
    home = energy.home
    direct_s = distances[cell, home] / speed
    waiting = float(model.held(np.array([wanted]), last_visit_s[[wanted]], np.array([now_s]))[0])
    best, best_gain = LAND, 0.0
    for target in range(energy.grid.n_cells):
        if not energy.affordable(left_wh, cell, target, heading):
            continue
        rounds = energy.leg(cell, target, heading)[1]
        arrive = now_s + rounds * energy.params.round_s
        worth = float(model.held(np.array([target]), last_visit_s[[target]], np.array([arrive]))[0])
        extra_s = max(rounds * energy.params.round_s + distances[target, home] / speed - direct_s, 0.0)
        gain = worth - waiting * -np.expm1(-b_per_s * extra_s)
        if gain > best_gain:
            best, best_gain = target, gain
    return best


def faster_first_leg(model: BufferModel, last_visit_s: np.ndarray, legs_s: np.ndarray, cell: int,
                     now_s: float, options: tuple[int, ...]) -> int:
    """Of `options` (the leg refused before the swap, the fresh plan's), the one whose head
    is expected to hold the most per second of the leg (the first on a tie)."""
    def rate(target: int) -> float:
        leg = float(legs_s[cell, target])
        held = model.held(np.array([target]), last_visit_s[[target]], np.array([now_s + leg]))
        return float(held[0]) / max(leg, 1.0)

    rates = [rate(t) for t in options]
    return options[int(np.argmax(rates))]
