"""The final sweep: empty every buffer that matters before the mission ends.

Events still in a head when the mission ends are never collected. After its last visit a
cell keeps receiving events at its rate w, so a route p_1 .. p_m that ends at the mission's
end leaves Σ w(p_i) · (time from its visit to the end) behind (the last cell is hovered over
until the end, so it leaves nothing). The order that leaves least puts busy cells last and
quiet ones first: the route is built backwards from the busiest cell, each time prepending
the cell with the highest rate per second of travel (Smith's ratio rule), then improved by
swapping neighbours while that helps.

`FinalSweep` keeps such a route up to date as the end nears and overrides the planner's
choice only when flying it would leave too little time for the route.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def route_seconds(start: int, route: list[int], legs: np.ndarray | list[list[float]]) -> float:
    """Flight time from `start` along `route` (0 for an empty route); `legs` as an array or,
    cheaper, as its `tolist` (legs are whole rounds: the sum is the same in any order)."""
    total, at = 0.0, start
    for c in route:
        total += legs[at][c]
        at = c
    return float(total)


def left_behind(route: list[int], rates: np.ndarray, legs_s: np.ndarray) -> float:
    """Events expected to arrive after each cell's visit, until the route's end."""
    if len(route) < 2:
        return 0.0
    path = np.asarray(route)
    to_end = np.cumsum(legs_s[path[:-1], path[1:]][::-1])[::-1]  # from each visit to the last
    return float(rates[path[:-1]] @ to_end)


def sweep_route(cells: list[int], rates: np.ndarray, legs_s: np.ndarray, start: int | None = None,
                busy_share: float = 1.0, max_passes: int = 8,
                rows: list[list[float]] | None = None) -> list[int]:
    """An order of `cells` that leaves few events behind (see the module docstring). The
    busiest cells that together get `busy_share` of the events are ordered busiest last;
    the others leave little behind whenever they are visited, so they come first, on a short
    path from `start` (nearest first, then 2-opt). `rows` is `legs_s.tolist()`, for a caller
    that builds many routes over the same legs."""
    todo = np.array(sorted(set(int(c) for c in cells)), dtype=np.int64)
    if len(todo) <= 1:
        return todo.tolist()
    rows = legs_s.tolist() if rows is None else rows
    rates = np.asarray(rates, dtype=float)
    rate_list = rates.tolist()
    by_rate = todo[np.argsort(-rates[todo], kind="stable")]
    share = np.cumsum(rates[by_rate]) / max(float(rates[by_rate].sum()), 1e-300)
    n_busy = len(todo) if start is None else int(np.searchsorted(share, busy_share - 1e-12)) + 1
    busy = _busiest_last(np.sort(by_rate[:n_busy]).tolist(), rate_list, rows)
    best = left_behind(busy, rates, legs_s)
    swaps = _SwapCosts(busy, rate_list, rows)
    for _ in range(max_passes):
        improved = False
        for i in range(len(busy) - 1):
            # a swap that clearly leaves more behind is not tried (the same routes, fewer calls)
            if swaps.change(i) > 1e-9 * (1.0 + abs(best)):
                continue
            trial = [*busy[:i], busy[i + 1], busy[i], *busy[i + 2:]]
            cost = left_behind(trial, rates, legs_s)
            if cost < best - 1e-12:
                busy, best, improved = trial, cost, True
                swaps.follow(busy)
        if not improved:
            break
    return _short_path(start, np.sort(by_rate[n_busy:]).tolist(), rows) + busy


class _SwapCosts:
    """What swapping neighbours i, i + 1 of a route changes in `left_behind`, in O(1) from the
    route's prefix sums of rates and suffix sums of legs (plain Python over its cells: rates
    and legs as the lists `tolist` makes of them)."""

    def __init__(self, route: list[int], rates: list[float], legs: list[list[float]]) -> None:
        self._rate, self._legs = rates, legs
        self.follow(route)

    def follow(self, route: list[int]) -> None:
        """Take `route` as the current one."""
        q = list(route)
        legs, rate = self._legs, self._rate
        to_end = [0.0] * len(q)  # flight time from each visit to the last
        for k in range(len(q) - 2, -1, -1):
            to_end[k] = legs[q[k]][q[k + 1]] + to_end[k + 1]
        before = [0.0] * (len(q) + 1)  # the rates of the visits before each
        for k, c in enumerate(q):
            before[k + 1] = before[k] + rate[c]
        self._q, self._to_end, self._before = q, to_end, before

    def change(self, i: int) -> float:
        """`left_behind` after swapping route[i] and route[i + 1], less before (to rounding)."""
        q, legs, rate = self._q, self._legs, self._rate
        a, b = q[i], q[i + 1]
        if i + 2 < len(q):
            nxt, tail = q[i + 2], self._to_end[i + 2]
            old_1, new_1 = legs[b][nxt] + tail, legs[a][nxt] + tail
        else:
            old_1 = new_1 = 0.0
        old_0, new_0 = legs[a][b] + old_1, legs[b][a] + new_1
        moved = new_0 - old_0 + (legs[q[i - 1]][b] - legs[q[i - 1]][a] if i else 0.0)
        return (self._before[i] * moved + rate[b] * new_0 - rate[a] * old_0
                + rate[a] * new_1 - rate[b] * old_1)


def _busiest_last(cells: list[int], rate: list[float], legs: list[list[float]]) -> list[int]:
    """Backwards from the busiest cell, by the highest rate per second of travel (plain
    Python over the few cells: a numpy call per step would cost more than the step)."""
    if not cells:
        return []
    at = max(cells, key=rate.__getitem__)  # the first of the busiest
    backwards = [at]
    left = [c for c in cells if c != at]
    while left:
        best, best_v = 0, -np.inf
        for pos, c in enumerate(left):
            v = rate[c] / max(legs[c][at], 1e-9)
            if v > best_v:
                best, best_v = pos, v
        at = left.pop(best)
        backwards.append(at)
    return backwards[::-1]


def _short_path(start: int | None, cells: list[int], legs: list[list[float]],
                max_passes: int = 4) -> list[int]:
    """A short open path through `cells` from `start`: nearest neighbour, then 2-opt (plain
    Python over the few cells)."""
    if not cells:
        return []
    todo = list(cells)
    out: list[int] = []
    at = start
    while todo:
        if at is None:
            k = 0
        else:
            row = legs[at]
            k = min(range(len(todo)), key=[row[t] for t in todo].__getitem__)  # the first of the nearest
        at = todo.pop(k)
        out.append(at)
    if start is None or len(out) < 3:
        return out
    path = [start, *out]
    last = len(path) - 1
    for _ in range(max_passes):
        improved = False
        for i in range(1, last):
            # Reversing path[i..j] swaps legs (i-1, i) and (j, j+1) for (i-1, j) and (i, j+1).
            prev, head = legs[path[i - 1]], path[i]
            leg_in, head_legs = prev[head], legs[head]
            best_j, best_gain = -1, -np.inf
            for j in range(i + 1, last + 1):
                pj = path[j]
                if j < last:
                    nxt = path[j + 1]
                    gain = (leg_in + legs[pj][nxt]) - (prev[pj] + head_legs[nxt])
                else:
                    gain = (leg_in + 0.0) - (prev[pj] + 0.0)
                if gain > best_gain:
                    best_j, best_gain = j, gain
            if best_gain > 1e-9:
                path[i:best_j + 1] = path[i:best_j + 1][::-1]
                improved = True
        if not improved:
            break
    return path[1:]


# now -> (cells to sweep, every cell's event rate per second, events each would hold by the end)
Targets = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


class FinalSweep:
    """The sweep route towards the mission end, and when it must be flown.

    While the route (from where the UAV is) fits in the time left after the planner's own
    choice, with `slack_s` to spare, the planner flies as it likes; from the first time it
    would not, the UAV follows the route to the end. The route is rebuilt on arriving in a
    new cell and every `replan_s` while hovering, so a cell found busier than believed is
    swept again later and one found empty drops out.
    If the route no longer fits in the time left, or takes longer than `longest_s`, the
    cells expected to hold least are left out; if what is left would collect less than
    `min_cover` of the events expected to wait, there is no sweep (yet): a partial sweep
    on a short mission costs more than it gathers.
    """

    def __init__(self, legs_s: np.ndarray, end_s: float, replan_s: float, slack_s: float = 0.0,
                 busy_share: float = 0.9, longest_s: float = np.inf, min_cover: float = 0.0) -> None:
        self.legs_s = legs_s
        self._rows = legs_s.tolist()  # the same legs as lists: routes are built in plain Python
        self.min_cover = min_cover
        self.busy_share = busy_share
        self.longest_s = longest_s
        self.end_s = end_s
        self.replan_s = replan_s
        self.slack_s = slack_s
        self.route: list[int] = []
        self.started = False  # once the route had to be flown, it is followed to the end
        self._built: tuple[int, float] | None = None  # (cell, time) of the last rebuild

    def override(self, cell: int, now_s: float, step: int, targets: Targets) -> int | None:
        """The cell to fly instead of `step`, or None to let the planner's choice stand."""
        built = self._built
        if built is None or built[0] != cell or now_s - built[1] >= self.replan_s:
            self.route = self._fitting(cell, now_s, targets)
            self._built = (cell, now_s)
        route = [c for c in self.route if c != cell] if self.route[:1] == [cell] else self.route
        if not route:
            return None
        after = now_s + self._rows[cell][step]
        if not self.started and after + route_seconds(step, route, self._rows) <= self.end_s - self.slack_s:
            return None
        self.started = True
        return route[0]

    def _fitting(self, cell: int, now_s: float, targets: Targets) -> list[int]:
        """The route from `cell`; while it cannot fit (in the time left, and in `longest_s`), the
        cells expected to hold least are left out (as many at once as the excess time would
        take at the route's mean leg)."""
        cells, rates, waiting = targets(now_s)
        chosen = sorted((c for c in cells.tolist() if c != cell), key=lambda c: (waiting[c], c))
        available = min(self.end_s - now_s, self.longest_s)
        wanted = float(waiting[chosen].sum())
        while True:
            route = sweep_route(chosen, rates, self.legs_s, start=cell, busy_share=self.busy_share,
                                rows=self._rows)
            seconds = route_seconds(cell, route, self._rows)
            excess = seconds - available
            if not route or excess <= 0:
                covered = float(waiting[route].sum()) if route else 0.0
                return route if covered >= self.min_cover * wanted else []
            chosen = chosen[max(1, int(excess / (seconds / len(route)))):]
