"""The cluster heads: each buffers its cell's events until the UAV arrives.

A handover gives the visitor every event that happened in the cell at or before the arrival
time and that no earlier visit took. The buffers are index pointers into each cell's
time-sorted events, so a handover costs one bisect. What it hands out are read-only copies
that own their memory: a view would carry the whole table in its `.base`, and so show a
planner events that have not happened yet.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np

from uavmon.planners.base import Visit
from uavmon.sim.scenario import Scenario

_NOTHING = np.zeros(0)
_NOTHING.flags.writeable = False


class ClusterHeads:
    """The buffers of one run (fresh pointers over the scenario's shared events)."""

    __slots__ = ("_buffers", "_taken")

    def __init__(self, scenario: Scenario) -> None:
        self._buffers = scenario.cell_buffers
        self._taken = [0] * len(self._buffers)

    def handover(self, cell: int, now_s: float) -> Visit:
        """The visit of `cell` at `now_s`: what its head has buffered since the last one."""
        times, times_np, irs_np = self._buffers[cell]
        lo = self._taken[cell]
        hi = bisect_right(times, now_s, lo)
        if hi == lo:
            return Visit(cell, now_s, _NOTHING, _NOTHING)
        self._taken[cell] = hi
        return Visit(cell, now_s, _sealed(times_np[lo:hi]), _sealed(irs_np[lo:hi]))

    def hover(self, cell: int, first_round: int, last_round: int, round_s: float) -> list[Visit]:
        """The visits of `cell` at the end of each round `first_round` .. `last_round`: a
        `handover` per round, but a stretch with nothing buffered costs one search."""
        times = self._buffers[cell][0]
        if bisect_right(times, last_round * round_s, self._taken[cell]) == self._taken[cell]:
            return [Visit(cell, r * round_s, _NOTHING, _NOTHING) for r in range(first_round, last_round + 1)]
        return [self.handover(cell, r * round_s) for r in range(first_round, last_round + 1)]

    def pending(self) -> int:
        """Events not yet handed over (including those that have not happened yet)."""
        return sum(len(b[0]) - k for b, k in zip(self._buffers, self._taken, strict=True))


def _sealed(values: np.ndarray) -> np.ndarray:
    """A read-only copy that owns its data (no `.base` back into the buffers)."""
    out = values.copy()
    out.flags.writeable = False
    return out
