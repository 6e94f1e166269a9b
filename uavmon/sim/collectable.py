"""The events as the references see them: grouped by cell and by the first round that can collect them.

A handover at the end of round T (instant T·round) takes every buffered event with t ≤ T·round
(`sim.heads`). So an event at t can first be collected at round r = the smallest T with
T·round ≥ t, and its VoI when collected at round T ≥ r is its worth at r times d^(T − r), with
d = e^(−B·round) the decay of one round. Events of one cell with the same r are one group: any
flight collects them together. The exact optimum (`sim.optimum`) and the relaxation bound
(`sim.relaxation`) both count VoI this way, which is the simulator's own accounting.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from uavmon.sim.scenario import Scenario


@dataclass(frozen=True)
class EventGroups:
    """Per group: its cell, its first collectable round and its VoI if collected then."""

    cell: np.ndarray  # int64
    first_round: np.ndarray  # int64, 0..n_rounds
    worth: np.ndarray  # float64
    decay: float  # d: the factor one round of waiting multiplies a VoI by
    n_rounds: int

    def __len__(self) -> int:
        return len(self.cell)


def first_rounds(t_s: np.ndarray, round_s: float) -> np.ndarray:
    """The smallest round T ≥ 0 with T·round ≥ t, computed as the simulator compares (floats)."""
    r = np.maximum(np.ceil(t_s / round_s), 0.0).astype(np.int64)
    r -= (r > 0) & ((r - 1) * round_s >= t_s)
    r += r * round_s < t_s
    return r


def event_groups(scenario: Scenario) -> EventGroups:
    """The groups of the events that a handover by the horizon can collect."""
    params, ev = scenario.params, scenario.events
    round_s, n_rounds = params.round_s, scenario.n_rounds
    b_per_s = params.voi_b_per_min / 60.0
    r = first_rounds(ev.t_s, round_s)
    keep = r <= n_rounds
    r, cell, t, ir = r[keep], ev.cell[keep].astype(np.int64), ev.t_s[keep], ev.ir[keep]
    worth = ir * np.exp(-b_per_s * (r * round_s - t))
    key = cell * (n_rounds + 1) + r
    uniq, inverse = np.unique(key, return_inverse=True)
    summed = np.bincount(inverse, weights=worth, minlength=len(uniq))
    return EventGroups(uniq // (n_rounds + 1), uniq % (n_rounds + 1), summed,
                       math.exp(-b_per_s * round_s), n_rounds)


MISS_SEARCH_NODES = 500_000  # nodes the search below may weigh (about 10 s at 8×8; a bound either way)


def unavoidable_misses(scenario: Scenario, max_nodes: int = MISS_SEARCH_NODES) -> int:
    """Events up to the horizon that no flight can collect: a lower bound on every planner's
    misses, the clairvoyant's and the optimum's included.

    Order the cells by their last visit (the last handover there). A cell left at round τ
    keeps every event first collectable after τ (`first_rounds`). The last one is left at
    round n at the latest; each earlier one at least its leg before the next (leg rounds obey
    the triangle inequality, however the UAV flies in between). A best-first search builds
    that order backwards from the end: a node is a suffix of it, each cell placed as late as
    it can be, and bounds its flights' misses by the suffix's own plus, for every cell not yet
    placed, what it would miss if left just one leg before the suffix's first. The bound only
    grows down the tree, so the first node popped whose unplaced cells would miss nothing is
    the least any flight misses, or less. Cells whose events ended well before (one longest
    leg) are set aside as missing nothing, which keeps the search to the cells that matter; once
    it has weighed `max_nodes` nodes it stops with the least bound still open, a bound all the
    same (tortoise 8×8, the largest table instance, needs 65,000).
    """
    from uavmon.model.travel import leg_rounds

    params, ev = scenario.params, scenario.events
    n_cells, n = scenario.grid.n_cells, scenario.n_rounds
    happened = ev.t_s <= scenario.horizon_s
    rounds = first_rounds(ev.t_s[happened], params.round_s)
    cells = ev.cell[happened]
    per_cell = [sorted(rounds[cells == c].tolist()) for c in range(n_cells)]
    legs = leg_rounds(scenario.grid, params)  # a cell's own leg is never read: it is placed
    search = _MissSearch(per_cell, legs.tolist(), int(legs.max()))
    for last in range(n_cells):
        search.push(1 << last, 0, last, n, search.missed(last, n))
    return search.run(max_nodes)


class _MissSearch:
    """The best-first search of `unavoidable_misses` (plain Python: a node is a few integers)."""

    def __init__(self, per_cell: list[list[int]], legs: list[list[int]], margin: int) -> None:
        self.per_cell, self.legs, self.margin = per_cell, legs, margin
        self.heap: list[tuple] = []
        self.seen: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
        self.pushed = 0

    def missed(self, cell: int, left_at: int) -> int:
        """Events of `cell` first collectable after round `left_at`."""
        events = self.per_cell[cell]
        return len(events) - bisect_right(events, left_at)

    def push(self, placed: int, aside: int, first: int, at: int, cost: int) -> None:
        """A suffix (`placed`, a bit mask) whose first cell is left at round `at`, missing `cost`."""
        open_cells: list[tuple[int, int]] = []
        for c, legs_c in enumerate(self.legs):
            if ((placed | aside) >> c) & 1:
                continue
            latest = at - legs_c[first]
            k = self.missed(c, latest)
            if k or self.missed(c, latest - self.margin):
                open_cells.append((c, k))
            else:
                aside |= 1 << c  # nothing to miss however it is placed: it cannot raise the bound
        for seen_at, seen_cost, seen_aside in self.seen.get((placed, first), ()):
            if seen_at >= at and seen_cost <= cost and seen_aside & aside == aside:
                return  # the same suffix cells, ending with the same one, no later and no better
        self.seen.setdefault((placed, first), []).append((at, cost, aside))
        self.pushed += 1
        bound = cost + sum(k for _, k in open_cells)
        heapq.heappush(self.heap, (bound, self.pushed, placed, aside, first, at, cost, open_cells))

    def run(self, max_nodes: int) -> int:
        while self.heap:
            bound, _, placed, aside, first, at, cost, open_cells = heapq.heappop(self.heap)
            if self.pushed >= max_nodes or not any(k for _, k in open_cells):
                return bound  # the least bound of all still open
            for c, _ in open_cells:
                left_at = at - self.legs[c][first]
                self.push(placed | 1 << c, aside, c, left_at, cost + self.missed(c, left_at))
        return 0
