"""TSP baseline: the shortest closed tour of all cell centres (`tour.closed_tour`), flown
over and over from the start cell. The path is fixed; the planner learns nothing."""

from __future__ import annotations

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.base import Visit
from uavmon.planners.tour import closed_tour


class TspPlanner:
    """Repeat one fixed tour; `decide` hands out its cells in order."""

    name = "tsp"
    deterministic = True  # draws no random numbers: one run stands for all of a scenario's runs

    def __init__(self, params: ModelParams) -> None:
        self.params = params

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self.tour = closed_tour(grid, start)
        self._position = 0  # index in `tour` of the cell the UAV was last sent to

    def decide(self, cell: int, now_s: float) -> int:
        """The cell after `cell` on the tour (resynchronised if the UAV is elsewhere)."""
        tour, i = self.tour, self._position
        if tour[i] != cell:
            i = tour.index(cell)
        self._position = (i + 1) % len(tour)
        return tour[self._position]

    def learn(self, visit: Visit) -> None:
        return None
