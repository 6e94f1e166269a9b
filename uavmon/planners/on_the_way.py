"""Stops on the way: a leg across the grid passes over cells it could empty for nothing.

A leg is flown in whole rounds (`model.travel.leg_rounds`), so flying A → C → B through a
cell C on the straight line costs what A → B does, or one round more (the rounding, and the
round hovered at C). Each stop hands over what C's head holds and shows which animals stay
there: a stay found is one whose next sightings a planner can meet (`stay_phases`). So a
leg that can spare the time goes through the cells on its way, each stop the one expected
to hold most VoI, until the time spared is used up.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def insertion_costs(legs_s: np.ndarray, a: list[int], b: list[int]) -> np.ndarray:
    """cost[i, c]: what flying a[i] -> c -> b[i] adds to the leg a[i] -> b[i]."""
    return legs_s[a] + legs_s[:, b].T - legs_s[a, b][:, None]


def stops_on_the_way(legs_s: np.ndarray, start: int, goal: int, spare_s: float,
                     worth: np.ndarray) -> list[int]:
    """The cells to stop at, in order, on the way from `start` to `goal` (neither included).
    Cells are taken by greatest `worth` (> 0), each put where it lengthens the path least,
    while that fits in what is still spare of `spare_s`."""
    if spare_s < 0 or start == goal:
        return []
    path = [start, goal]
    free = worth > 0
    free[[start, goal]] = False
    left = spare_s
    while free.any():
        cost = insertion_costs(legs_s, path[:-1], path[1:])  # c between path[i] and path[i + 1]
        where, added = cost.argmin(axis=0), cost.min(axis=0)
        fits = free & (added <= left + 1e-9)
        if not fits.any():
            break
        c = int(np.argmax(np.where(fits, worth, -np.inf)))
        path.insert(int(where[c]) + 1, c)
        left -= float(added[c])
        free[c] = False
    return path[1:-1]


class StopsOnTheWay:
    """`stops_on_the_way` over one grid's legs, with each move's cheapest stop known (per
    start cell, worked out the first time a move leaves it): most moves have no cell on their
    way that fits, and are answered at once."""

    def __init__(self, legs_s: np.ndarray) -> None:
        self.legs_s = legs_s
        self._cheapest: dict[int, np.ndarray] = {}

    def cheapest(self, start: int) -> np.ndarray:
        """The least any one stop adds to the leg from `start` to each cell (start and goal
        themselves excluded; inf where no cell can be between)."""
        row = self._cheapest.get(start)
        if row is None:
            n = len(self.legs_s)
            extra = insertion_costs(self.legs_s, [start] * n, list(range(n)))  # [goal, c]
            extra[:, start] = np.inf
            np.fill_diagonal(extra, np.inf)
            row = self._cheapest[start] = extra.min(axis=1)
        return row

    def stops(self, start: int, goal: int, spare_s: float, worth: Callable[[], np.ndarray]) -> list[int]:
        """The stops from `start` to `goal` in `spare_s`; `worth` is asked only if one fits."""
        if spare_s < 0 or start == goal or self.cheapest(start)[goal] > spare_s + 1e-9:
            return []
        return stops_on_the_way(self.legs_s, start, goal, spare_s, worth())
