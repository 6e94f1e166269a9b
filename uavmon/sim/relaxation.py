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

The per-round relaxation (`_CellRounds`) is tighter and about W times the work, so it is tried
only up to PER_ROUND_MAX cell-rounds, and the lower of the two is the bound. Every round belongs
to one cell: the one the UAV hovers at or flies to. A cell's rounds are its stays (one round
each, a handover at the end) and its arrivals from elsewhere, each owning at least the shortest
leg into the cell, and never sooner than twice that after the cell's previous handover (the UAV
left and came back). A handover collects what the cell's head holds, exactly as in the
simulator. Every flight gives each round exactly one owner, so pricing "at most one owner per
round" with λ_T ≥ 0 again splits it into one programme per cell, here over rounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavmon.model.grid import START_CELL
from uavmon.sim.collectable import EventGroups, event_groups
from uavmon.sim.scenario import Scenario

DEFAULT_ITERATIONS = 60
PER_ROUND_MAX = 200_000  # cell-rounds up to which the per-round relaxation is tried too
PER_ROUND_ITERATIONS = 30
PER_ROUND_LOOKBACK = 200  # rounds beyond twice the shortest leg looked back at exactly
SURPLUS = 1e-4  # the share of a group's worth the lookback may overcount (looser, never invalid)


@dataclass
class RelaxationBound:
    """The bound and how it was reached."""

    voi: float  # no flight of the scenario collects more
    method: str  # "windows" or "rounds": which relaxation gave it ("hover" on a one-cell grid)
    prices: int  # windows or rounds priced
    iterations: int
    first: float  # that relaxation's bound at λ = 0


def relaxation_bound(scenario: Scenario, iterations: int = DEFAULT_ITERATIONS,
                     lower: float | None = None, per_round_max: int = PER_ROUND_MAX) -> RelaxationBound:
    """The lower of the two Lagrangian bounds of `scenario` (the per-round one only up to
    `per_round_max` cell-rounds); `lower` (a VoI some flight reached) steers the steps."""
    groups = event_groups(scenario)
    legs = np.array(scenario.leg_rounds, dtype=np.int64)
    n_cells, n_rounds = scenario.grid.n_cells, scenario.n_rounds
    earliest = legs[START_CELL].copy()
    earliest[START_CELL] = 0
    if n_cells == 1:  # hovering collects every group the round it can
        total = float(groups.worth.sum())
        return RelaxationBound(total, "hover", n_rounds + 1, 0, total)
    width = int(legs[~np.eye(n_cells, dtype=bool)].min())
    windows = _CellWindows(groups, earliest, width, n_rounds)
    best = _descend(windows, windows.n_windows, iterations, lower, "windows")
    if n_cells * (n_rounds + 1) <= per_round_max:
        rounds = _CellRounds(groups, legs, earliest, n_rounds, PER_ROUND_LOOKBACK)
        per_round = _descend(rounds, n_rounds + 1, PER_ROUND_ITERATIONS, lower, "rounds")
        if per_round.voi < best.voi:
            best = per_round
    return best


def _descend(problem: _CellWindows | _CellRounds, n_prices: int, iterations: int, lower: float | None,
             method: str) -> RelaxationBound:
    """Projected subgradient steps on the prices (Polyak's rule towards `lower`, halved when
    stalled); every iterate is a valid bound and the lowest is returned."""
    lam = np.zeros(n_prices)
    best = first = math.inf
    target = 0.0 if lower is None else float(lower)
    step_scale, stalled, done = 1.0, 0, 0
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
        problem.fix_slope(slope)
        slope[(lam <= 0) & (slope > 0)] = 0.0  # projected: λ cannot go below 0
        norm = float(slope @ slope)
        if norm == 0.0:
            break  # at most one owner everywhere and no slack to price: λ is optimal
        step = step_scale * max(value - target, 1e-6 * value) / norm
        lam = np.maximum(lam - step * slope, 0.0)
    return RelaxationBound(float(best), method, n_prices, done, float(first))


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

    def fix_slope(self, slope: np.ndarray) -> None:
        """Every window has a price."""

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


class _CellRounds:
    """The tighter, per-round relaxation (see `presence_bound`), all cells at once."""

    def __init__(self, groups: EventGroups, legs: np.ndarray, earliest: np.ndarray, n_rounds: int,
                 extra: int) -> None:
        n_cells = len(earliest)
        self.n_rounds = n_rounds
        d = groups.decay
        self.w = np.zeros((n_cells, n_rounds + 1))
        np.add.at(self.w, (groups.cell, groups.first_round), groups.worth)
        self.s = np.zeros_like(self.w)  # every group so far, valued at T
        self.s[:, 0] = self.w[:, 0]
        for t in range(1, n_rounds + 1):
            self.s[:, t] = d * self.s[:, t - 1] + self.w[:, t]
        off = legs + np.where(np.eye(n_cells, dtype=bool), np.iinfo(np.int64).max // 4, 0)
        self.m = off.min(axis=0)  # the shortest leg into each cell
        self.earliest = earliest
        self.gap = int(2 * self.m.min())  # leaving a cell and coming back takes ≥ 2 m rounds
        self.k = max(int(2 * self.m.max()) + extra, self.gap)
        # For a block of `gap` rounds t0 + i and earlier handovers e = t0 − k + l: the wait
        # j = k + i − l, its decay, and −inf where j is too short (< 2 m) or beyond the lookback.
        i = np.arange(self.gap)[:, None]
        j = self.k + i - np.arange(self.k - self.gap + self.gap)[None, :]
        self.block_decay = d ** np.clip(j, 0, self.k).astype(float)
        self.block_mask = np.where((j[None] >= 2 * self.m[:, None, None]) & (j[None] <= self.k), 0.0, -np.inf)

    def fix_slope(self, slope: np.ndarray) -> None:
        """Round 0 (the start's handover) has no price."""
        slope[0] = 0.0

    def solve(self, lam: np.ndarray) -> tuple[float, np.ndarray]:
        """Σλ + Σ_cells best(cell) at prices λ (per round), and how many cells own each round.

        Rounds go in blocks of `gap`: an arrival from elsewhere at t depends on handovers at
        t − gap or earlier only, so a whole block's arrivals are scored at once; the stays chain
        within the block in closed form, h[t] − G[t] = max(h[t − 1] − G[t − 1], arrival[t] − G[t])
        with G the running sum of (what a stay collects − its price)."""
        n_cells = len(self.m)
        n, k, gap, m = self.n_rounds, self.k, self.gap, self.m
        w, s = self.w, self.s
        cum = np.concatenate(([0.0], np.cumsum(lam[1:])))  # cum[T] = Σ_{1..T} λ
        g = np.concatenate((np.zeros((n_cells, 1)), np.cumsum(w[:, 1:] - lam[None, 1:], axis=1)), axis=1)
        h = np.full((n_cells, n + 1), -np.inf)
        how = np.zeros((n_cells, n + 1), dtype=np.int64)  # 0 stay, 1 from an earlier handover, 2 first
        prev = np.full((n_cells, n + 1), -1, dtype=np.int64)
        h[START_CELL, 0] = w[START_CELL, 0]
        prefix = np.full((n_cells, n + 1), -np.inf)  # max h[:, :e + 1]
        prefix_arg = np.zeros((n_cells, n + 1), dtype=np.int64)
        prefix[:, 0], prefix_arg[:, 0] = h[:, 0], 0
        not_start = (np.arange(n_cells) != START_CELL)[:, None]
        for t0 in range(1, n + 1, gap):
            ts = np.arange(t0, min(t0 + gap, n + 1))
            approach = cum[ts][None, :] - cum[np.maximum(ts[None, :] - m[:, None], 0)]
            gain = s[:, ts] - approach
            best = np.full((n_cells, len(ts)), -np.inf)
            kind = np.zeros((n_cells, len(ts)), dtype=np.int64)
            came = np.full((n_cells, len(ts)), -1, dtype=np.int64)
            lo, hi = max(0, t0 - k), ts[-1] - gap
            if hi >= lo:
                e = np.arange(lo, hi + 1)
                first_l = lo - (t0 - k)
                cols = slice(first_l, first_l + len(e))
                rows_i = slice(0, len(ts))
                cand = (h[:, None, lo:hi + 1] - s[:, None, lo:hi + 1] * self.block_decay[None, rows_i, cols]
                        + self.block_mask[:, rows_i, cols])
                pick = np.argmax(cand, axis=2)
                move = np.take_along_axis(cand, pick[:, :, None], axis=2)[:, :, 0] + gain
                take = move > best
                best, kind = np.where(take, move, best), np.where(take, 1, kind)
                came = np.where(take, e[pick], came)
            far_at = ts - k - 1
            if far_at[-1] >= 0:
                idx = np.maximum(far_at, 0)
                far = np.where(far_at[None, :] >= 0, prefix[:, idx], -np.inf) + gain
                take = far > best
                best, kind = np.where(take, far, best), np.where(take, 1, kind)
                came = np.where(take, prefix_arg[:, idx], came)
            first = np.where((ts[None, :] >= self.earliest[:, None]) & not_start, gain, -np.inf)
            take = first > best
            best, kind, came = np.where(take, first, best), np.where(take, 2, kind), np.where(take, -1, came)
            # the stays, chained in closed form
            base = h[:, t0 - 1] - g[:, t0 - 1]
            chained = np.maximum(base[:, None], np.maximum.accumulate(best - g[:, ts], axis=1))
            block = g[:, ts] + chained
            stayed = block > best
            h[:, ts] = block
            how[:, ts] = np.where(stayed, 0, kind)
            prev[:, ts] = np.where(stayed, ts[None, :] - 1, came)
            run = np.maximum.accumulate(np.concatenate((prefix[:, t0 - 1:t0], block), axis=1), axis=1)[:, 1:]
            new_arg = np.where(block >= run, ts[None, :], -1)
            new_arg = np.maximum.accumulate(np.concatenate((prefix_arg[:, t0 - 1:t0], new_arg), axis=1),
                                            axis=1)[:, 1:]
            prefix[:, ts], prefix_arg[:, ts] = run, new_arg
        owned = np.zeros(n + 2)
        total = float(lam[1:].sum())
        for c in range(n_cells):
            t = int(np.argmax(h[c]))
            if not h[c, t] > 0:
                continue
            total += float(h[c, t])
            while t > 0:
                start = t if how[c, t] == 0 else max(t - int(m[c]) + 1, 1)
                owned[start] += 1
                owned[t + 1] -= 1
                t = int(prev[c, t])
        return total, np.cumsum(owned)[: n + 1]
