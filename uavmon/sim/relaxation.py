"""An upper bound on the VoI of any flight that holds at full size: one cell per window, priced.

W = the shortest leg between two different cells, in rounds. Two handovers at different cells are
at least W rounds apart (the UAV flies between them), so in every window of W consecutive rounds
all handovers are at one cell: each window has at most one "owner". Relax everything else:
- a group of events (`sim.collectable`) whose first collectable round falls in a window its cell
  owns is worth what hovering would collect (its worth at that round, or at the round the UAV can
  first be there from the start cell);
- otherwise it waits for its cell's next owned window, and is worth its value at that window's
  first round (none if there is none).
Every real flight gives each window the owner of its handovers and collects no more than that
relaxation counts, so the relaxation's optimum bounds every flight. Its coupling — at most one
owner per window — is priced with Lagrange multipliers λ ≥ 0: for any λ, Σλ + Σ_cells (best
windows for that cell alone, each owned window costing λ) is an upper bound (weak duality), and
each cell's problem is a dynamic programme over its windows. Subgradient steps lower the bound;
every iterate is valid, the lowest is kept.

A cell's programme looks back at most `lookback` windows for its previous owned window; beyond
that it counts every earlier group as still waiting (more than a flight could collect, so the
bound stays valid, and the surplus is below SURPLUS of each group's worth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavmon.sim.collectable import EventGroups, event_groups
from uavmon.sim.scenario import START_CELL, Scenario

DEFAULT_ITERATIONS = 60
SURPLUS = 1e-4  # the share of a group's worth the lookback may overcount (looser, never invalid)


@dataclass
class RelaxationBound:
    """The bound and how it was reached."""

    voi: float  # no flight of the scenario collects more
    window_rounds: int
    windows: int
    iterations: int
    first: float  # the bound at λ = 0 (each cell owning every window it can reach)


def relaxation_bound(scenario: Scenario, iterations: int = DEFAULT_ITERATIONS,
                     lower: float | None = None) -> RelaxationBound:
    """The Lagrangian bound of `scenario`; `lower` (a VoI some flight reached) steers the steps."""
    groups = event_groups(scenario)
    legs = np.array(scenario.leg_rounds, dtype=np.int64)
    n_cells, n_rounds = scenario.grid.n_cells, scenario.n_rounds
    earliest = legs[START_CELL].copy()
    earliest[START_CELL] = 0
    if n_cells == 1:  # hovering collects every group the round it can
        total = float(groups.worth.sum())
        return RelaxationBound(total, n_rounds + 1, 1, 0, total)
    off_diagonal = legs[~np.eye(n_cells, dtype=bool)]
    width = int(off_diagonal.min())
    problem = _CellWindows(groups, earliest, width, n_rounds)
    lam = np.zeros(problem.n_windows)
    best = first = math.inf
    target = 0.0 if lower is None else float(lower)
    step_scale, stalled = 1.0, 0
    done = 0
    for done in range(1, iterations + 1):
        value, owners = problem.solve(lam)
        if done == 1:
            first = value
        if not value >= best - 1e-9 * max(1.0, abs(value)):
            best, stalled = value, 0
        else:
            stalled += 1
            if stalled >= 4:
                step_scale, stalled = step_scale / 2, 0
        slope = 1.0 - owners
        slope[(lam <= 0) & (slope > 0)] = 0.0  # projected: λ cannot go below 0
        norm = float(slope @ slope)
        if norm == 0.0:
            break  # at most one owner everywhere and no slack to price: λ is optimal
        step = step_scale * max(value - target, 1e-6 * value) / norm
        lam = np.maximum(lam - step * slope, 0.0)
    return RelaxationBound(float(best), width, problem.n_windows, done, float(first))


class _CellWindows:
    """Every cell's programme over the windows, solved for all cells at once (numpy over cells)."""

    def __init__(self, groups: EventGroups, earliest: np.ndarray, width: int, n_rounds: int) -> None:
        n_cells = len(earliest)
        self.n_windows = n_windows = n_rounds // width + 1
        d = groups.decay
        self.step_decay = d ** width  # one window of waiting
        window = groups.first_round // width
        cell = groups.cell
        last_round = np.minimum((np.arange(n_windows) + 1) * width - 1, n_rounds)
        self.feasible = last_round[None, :] >= earliest[:, None]  # (cells, windows)
        self.first_window = np.argmax(self.feasible, axis=1)
        # Owned: a group is worth its value at max(its round, the cell's earliest round).
        own_round = np.maximum(groups.first_round, earliest[cell])
        self.hover = np.zeros((n_cells, n_windows))
        np.add.at(self.hover, (cell, window), groups.worth * d ** (own_round - groups.first_round))
        # Waiting: A[c, q] = the window's groups valued at the window's first round q·W (≥ 1).
        self.at_start = np.zeros((n_cells, n_windows))
        np.add.at(self.at_start, (cell, window), groups.worth * d ** (window * width - groups.first_round))
        # The first owned window may start before the UAV can be there: wait to its earliest round.
        q0 = self.first_window
        self.first_factor = d ** np.maximum(earliest - q0 * width, 0)
        if self.step_decay > 0:
            self.lookback = max(1, min(n_windows, math.ceil(math.log(SURPLUS) / math.log(self.step_decay))))
        else:
            self.lookback = 1

    def solve(self, lam: np.ndarray) -> tuple[float, np.ndarray]:
        """Σλ + Σ_cells best(cell) at prices λ, and how many cells own each window there."""
        n_cells, n_windows = self.hover.shape
        k, dd = self.lookback, self.step_decay
        neg = -np.inf
        f = np.full((n_cells, n_windows), neg)
        choice = np.zeros((n_cells, n_windows), dtype=np.int64)  # j > 0: previous owned q − j; 0: none
        far_from = np.full((n_cells, n_windows), -1, dtype=np.int64)  # −1 or the prefix-argmax window
        between = np.zeros((n_cells, k + 1))  # between[:, j]: groups strictly between q − j and q, at q
        recent = np.full((n_cells, k + 1), neg)  # recent[:, j] = f[:, q − j]
        waiting_all = np.zeros(n_cells)  # every earlier group, valued at q·W
        prefix_max = np.full(n_cells, neg)  # max f over windows ≤ q − k − 1
        prefix_arg = np.full(n_cells, -1, dtype=np.int64)
        rows = np.arange(n_cells)
        for q in range(n_windows):
            if q > 0:
                # windows move on by one: every waiting group ages one window
                between[:, 2:] = dd * (between[:, 1:-1] + self.at_start[:, q - 1:q])
                between[:, 1] = 0.0
                recent[:, 1:] = recent[:, :-1]
                recent[:, 1] = f[:, q - 1]
                waiting_all = dd * (waiting_all + self.at_start[:, q - 1])
                old = q - k - 1
                if old >= 0:
                    better = f[:, old] > prefix_max
                    prefix_max = np.where(better, f[:, old], prefix_max)
                    prefix_arg = np.where(better, old, prefix_arg)
            feasible = self.feasible[:, q]
            if not feasible.any():
                continue
            none = waiting_all * np.where(q == self.first_window, self.first_factor, 1.0)
            near = recent[:, 1:] + between[:, 1:]
            j_best = np.argmax(near, axis=1)
            near_best = near[rows, j_best]
            far = prefix_max + waiting_all
            carry = np.maximum(np.maximum(none, near_best), far)
            f[:, q] = np.where(feasible, self.hover[:, q] - lam[q] + carry, neg)
            choice[:, q] = np.where(near_best >= np.maximum(none, far), j_best + 1, 0)
            took_far = (far > np.maximum(none, near_best)) & (choice[:, q] == 0)
            far_from[:, q] = np.where(took_far, prefix_arg, -1)
        owners = np.zeros(n_windows)
        total = float(lam.sum())
        for c in range(n_cells):
            q = int(np.argmax(f[c]))
            if not f[c, q] > 0:
                continue
            total += float(f[c, q])
            while q >= 0:
                owners[q] += 1
                if choice[c, q] > 0:
                    q -= int(choice[c, q])
                else:
                    q = int(far_from[c, q])
        return total, owners
