"""The final sweep: empty every buffer that matters just before the mission ends.

Events still in a head when the mission ends are never collected. After its last visit a
cell keeps receiving events at its rate w, so a route p_1 .. p_m that ends at the mission's
end leaves Σ w(p_i) · (time from its visit to the end) behind (the last cell is hovered over
until the end, so it leaves nothing). The order that leaves least puts busy cells last and
quiet ones first: the route is built backwards from the busiest cell, each time prepending
the cell with the highest rate per second of travel (Smith's ratio rule), then improved by
swapping neighbours while that helps.
"""

from __future__ import annotations

import numpy as np


def route_seconds(start: int, route: list[int], legs_s: np.ndarray) -> float:
    """Flight time from `start` along `route` (0 for an empty route)."""
    total, at = 0.0, start
    for cell in route:
        total += float(legs_s[at, cell])
        at = cell
    return total


def left_behind(route: list[int], rates: np.ndarray, legs_s: np.ndarray) -> float:
    """Events expected to arrive after each cell's visit, until the route's end."""
    total, after = 0.0, 0.0
    for i in range(len(route) - 1, 0, -1):
        after += float(legs_s[route[i - 1], route[i]])
        total += float(rates[route[i - 1]]) * after
    return total


def sweep_route(cells: list[int], rates: np.ndarray, legs_s: np.ndarray, max_passes: int = 8) -> list[int]:
    """An order of `cells` that leaves few events behind (see the module docstring)."""
    todo = list(dict.fromkeys(int(c) for c in cells))
    if len(todo) <= 1:
        return todo
    last = max(todo, key=lambda c: (rates[c], -c))
    todo.remove(last)
    backwards = [last]
    while todo:
        head = backwards[-1]
        nxt = max(todo, key=lambda c: (rates[c] / max(float(legs_s[c, head]), 1e-9), -c))
        todo.remove(nxt)
        backwards.append(nxt)
    route = backwards[::-1]
    best = left_behind(route, rates, legs_s)
    for _ in range(max_passes):
        improved = False
        for i in range(len(route) - 1):
            trial = [*route[:i], route[i + 1], route[i], *route[i + 2:]]
            cost = left_behind(trial, rates, legs_s)
            if cost < best - 1e-12:
                route, best, improved = trial, cost, True
        if not improved:
            break
    return route
