"""Greedy baseline: fly to the neighbour whose last visit handed over the most IR.

"Last-seen IR sum" of a cell is the IR total of the events collected on the most recent visit
to it (0 before the first one, and 0 again after a visit that found nothing). Ties, including
the all-zero start, are broken uniformly at random.

The paper's sentence ("the UAV always flies to a neighbor grid with the highest IR") reads two
ways, and both are here:
- `greedy`: the up-to-8 adjacent cells only; it never stays;
- `greedy-stay`: the adjacent cells and the cell itself, as the MDP's actions are ("visiting
  the neighboring states or staying in the same state"); a stay is a one-round hover whose
  handover is its last-seen IR, so it camps in a cell while that cell keeps paying.
"""

from __future__ import annotations

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.base import Visit
from uavmon.planners.draws import Draws


class GreedyPlanner:
    """Pursue the highest IR last seen next door (the paper's local-minimum trap)."""

    name = "greedy"
    may_stay = False

    def __init__(self, params: ModelParams) -> None:
        self.params = params

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self._neighbours = [[c] * self.may_stay + grid.neighbours(c) for c in range(grid.n_cells)]
        self._last_seen = [0.0] * grid.n_cells
        self._draws = Draws(rng)

    def decide(self, cell: int, now_s: float) -> int:
        neighbours = self._neighbours[cell]
        if not neighbours:  # a 1x1 grid: nowhere else to go
            return cell
        seen = self._last_seen
        best = max(seen[n] for n in neighbours)
        ties = [n for n in neighbours if seen[n] == best]
        return ties[0] if len(ties) == 1 else ties[self._draws.below(len(ties))]

    def learn(self, visit: Visit) -> None:
        self._last_seen[visit.cell] = visit.ir_sum

    def last_seen(self, cell: int) -> float:
        return self._last_seen[cell]


class GreedyStayPlanner(GreedyPlanner):
    """The second reading: the neighbours and the cell itself (the MDP's nine actions)."""

    name = "greedy-stay"
    may_stay = True
