"""Random baseline: the next cell is uniform over all cells of the network.

The current cell is one of them (drawing it means hovering for one round), so every cell,
near or far, has probability 1 / n_cells.
"""

from __future__ import annotations

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.base import Visit
from uavmon.planners.draws import Draws


class RandomPlanner:
    """Fly anywhere, uniformly; learns nothing."""

    name = "random"

    def __init__(self, params: ModelParams) -> None:
        self.params = params

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self._n = grid.n_cells
        self._draws = Draws(rng)

    def decide(self, cell: int, now_s: float) -> int:
        return self._draws.below(self._n)

    def learn(self, visit: Visit) -> None:
        return None
