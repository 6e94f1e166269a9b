"""The events as the references see them: grouped by cell and by the first round that can collect them.

A handover at the end of round T (instant T·round) takes every buffered event with t ≤ T·round
(`sim.heads`). So an event at t can first be collected at round r = the smallest T with
T·round ≥ t, and its VoI when collected at round T ≥ r is its worth at r times d^(T − r), with
d = e^(−B·round) the decay of one round. Events of one cell with the same r are one group: any
flight collects them together. The exact optimum (`sim.optimum`) and the relaxation bound
(`sim.relaxation`) both count VoI this way, which is the simulator's own accounting.
"""

from __future__ import annotations

import math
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


def unavoidable_misses(scenario: Scenario) -> int:
    """Events up to the horizon that no flight can collect: a lower bound on every planner's
    misses, the clairvoyant's and the optimum's included.

    Order the cells by their last visit. Whatever the flight, some cell f is left last (at
    round n, the horizon's whole rounds, at the latest) and some g just before it (by round
    n − legs[g][f]); every other cell c is left before g, so by n − legs[g][f] − legs[c][g]
    (leg rounds obey the triangle inequality: they round distances up). A cell's events first
    collectable after the round it is left stay in its head. The bound is the least such
    count over the pairs (f, g); it looks at the last two legs only, so it is loose where a
    sweep must visit many cells near the end."""
    from uavmon.model.travel import leg_rounds

    params, ev = scenario.params, scenario.events
    n_cells, n = scenario.grid.n_cells, scenario.n_rounds
    happened = ev.t_s <= scenario.horizon_s
    rounds = first_rounds(ev.t_s[happened], params.round_s)
    cells = ev.cell[happened].astype(np.int64)
    legs = leg_rounds(scenario.grid, params).astype(np.int64)
    np.fill_diagonal(legs, 0)
    per_cell = [np.sort(rounds[cells == c]) for c in range(n_cells)]
    if n_cells == 1:
        return int(np.count_nonzero(per_cell[0] > n))

    def after(c: int, left_at: np.ndarray) -> np.ndarray:
        """Events of cell c first collectable after each round in `left_at`."""
        return len(per_cell[c]) - np.searchsorted(per_cell[c], left_at, side="right")

    own = np.array([np.count_nonzero(r > n) for r in per_cell])  # per f, left last: after round n
    least = np.iinfo(np.int64).max
    for g in range(n_cells):
        g_left = n - legs[g]  # per f: the latest round g can be left, f still to come
        missed = after(g, g_left) + own
        for c in range(n_cells):
            if c != g:  # every c but f: left before g (f's own count is `own`, taken off below)
                missed += after(c, g_left - legs[c, g])
        missed -= np.array([after(f, g_left[f:f + 1] - legs[f, g])[0] for f in range(n_cells)])
        missed[g] = least  # f ≠ g
        least = min(least, int(missed.min()))
    return least
