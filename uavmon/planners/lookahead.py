"""Receding-horizon choice of the next cell: score short flight plans, fly the first leg.

A plan is up to `depth` legs from the current cell, to any cell (not only neighbours), then
a hover at the last one until the window ends `window_s` from now. The first leg may be a
one-round hover where the UAV is. Each plan is scored, all at once with numpy, by
- the VoI each visit collects: what the cell's head holds on arrival (`BufferModel.held`,
  counting from the cell's last visit, real or earlier in the same plan);
- the VoI of the final hover (`BufferModel.hovered`), none if the last leg is still in the
  air when the window ends;
- plus `residual_weight` x the VoI still buffered everywhere at the window's end: value that
  a later plan can still collect, though some of it will have decayed by then. Without it a
  plan that empties a buffer just before the window closes would look better than one that
  leaves it to fill (and keeps the UAV where the events are).
Plans are compared over the same window, so a short leg and a long one are weighed fairly.
The legs go to the current cell and the `breadth` cells that promise most (a cell's value
on arrival plus hovering there to the window's end), so the cost stays bounded on big grids.
"""

from __future__ import annotations

import itertools
from typing import Protocol

import numpy as np

STOP = -1  # in a plan pattern: no more legs, hover where the UAV is


class BufferModel(Protocol):
    """What the planner believes (or, for the clairvoyant reference, knows) of the buffers.
    Arrays are element-wise: cells[i], since_s[i], at_s[i]."""

    def held(self, cells: np.ndarray, since_s: np.ndarray, at_s: np.ndarray) -> np.ndarray:
        """VoI a head hands over at `at_s` if it was last emptied at `since_s`."""

    def hovered(self, cells: np.ndarray, from_s: np.ndarray, to_s: np.ndarray) -> np.ndarray:
        """VoI collected by hovering over `cells` from `from_s` to `to_s` (whole rounds)."""


def plan_patterns(breadth: int, depth: int) -> np.ndarray:
    """Every plan of up to `depth` legs over candidate indices 0..breadth (0 = the current cell),
    as (K, depth) rows; a leg never repeats the one before it, and STOP pads short plans.
    Row order is deterministic (ties go to the first row)."""
    rows = set()
    for seq in itertools.product(range(breadth + 1), repeat=depth):
        row = list(seq)
        for k in range(1, depth):
            if row[k - 1] == STOP or row[k] == row[k - 1]:
                row[k] = STOP
        rows.add(tuple(row))
    return np.array(sorted(rows, key=lambda r: [c if c != STOP else breadth + 1 for c in r]), dtype=np.int64)


class Lookahead:
    """Scores plans over a window and returns the first leg of the best one."""

    def __init__(self, legs_s: np.ndarray, depth: int, breadth: int, window_s: float,
                 residual_weight: float) -> None:
        if depth < 1 or breadth < 0 or window_s <= 0:
            raise ValueError("lookahead needs depth >= 1, breadth >= 0 and a positive window")
        self.legs_s = np.asarray(legs_s, dtype=float)
        n = len(self.legs_s)
        self.breadth = min(breadth, n - 1)
        self.depth = depth
        self.window_s = window_s
        self.residual_weight = residual_weight
        self.patterns = plan_patterns(self.breadth, depth)

    def candidates(self, cell: int, now_s: float, end_s: float, last_visit_s: np.ndarray,
                   model: BufferModel) -> np.ndarray:
        """The current cell first, then the `breadth` most promising others."""
        n = len(self.legs_s)
        cells = np.arange(n)
        arrive = now_s + self.legs_s[cell]
        promise = (model.held(cells, last_visit_s, arrive)
                   + model.hovered(cells, arrive, np.maximum(arrive, end_s)))
        promise[arrive > end_s] = -np.inf
        promise[cell] = np.inf
        return np.argsort(-promise, kind="stable")[: self.breadth + 1]

    def plan(self, cell: int, now_s: float, last_visit_s: np.ndarray, model: BufferModel,
             end_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(plans as cell rows with STOP padding, their scores), the window ending at `end_s`
        (default now + window)."""
        end = now_s + self.window_s if end_s is None else min(end_s, now_s + self.window_s)
        cand = self.candidates(cell, now_s, end, last_visit_s, model)
        pats = self.patterns
        plans = np.where(pats == STOP, STOP, cand[np.maximum(pats, 0)])
        k_plans = len(plans)
        legs = self.legs_s
        where_s = np.full(k_plans, float(now_s))
        at = np.full(k_plans, cell)
        alive = np.ones(k_plans, dtype=bool)
        in_air = np.zeros(k_plans, dtype=bool)
        score = np.zeros(k_plans)
        arrivals: list[np.ndarray] = []  # per leg: arrival time, or NaN if not flown / too late
        for k in range(self.depth):
            moving = alive & (plans[:, k] != STOP)
            nxt = np.where(moving, plans[:, k], at)
            t = where_s + legs[at, nxt]
            in_air |= moving & (t > end)
            arrived = moving & (t <= end)
            since = last_visit_s[nxt]
            for earlier, t_earlier in zip(plans.T[:k], arrivals, strict=True):
                again = (earlier == nxt) & ~np.isnan(t_earlier)
                since = np.where(again, t_earlier, since)
            score += np.where(arrived, model.held(nxt, since, t), 0.0)
            arrivals.append(np.where(arrived, t, np.nan))
            alive = arrived
            where_s = np.where(arrived, t, where_s)
            at = np.where(arrived, nxt, at)
        hovering = ~in_air
        score += np.where(hovering, model.hovered(at, where_s, np.full(k_plans, end)), 0.0)
        if self.residual_weight:
            score += self.residual_weight * self._residual(plans, arrivals, at, hovering, end, last_visit_s,
                                                          model)
        return plans, score

    def best_step(self, cell: int, now_s: float, last_visit_s: np.ndarray, model: BufferModel,
                  end_s: float | None = None) -> tuple[int, float]:
        """The first leg of the best plan (the current cell: hover one round), and by how much
        the best plan beats the best one that starts otherwise (inf if there is none)."""
        plans, score = self.plan(cell, now_s, last_visit_s, model, end_s)
        best = int(np.argmax(score))
        step = int(plans[best, 0])
        others = score[plans[:, 0] != step]
        return step, float(score[best] - others.max()) if others.size else np.inf

    def _residual(self, plans: np.ndarray, arrivals: list[np.ndarray], final: np.ndarray,
                  hovering: np.ndarray, end: float, last_visit_s: np.ndarray,
                  model: BufferModel) -> np.ndarray:
        """VoI left in all buffers at the window's end, after each plan's visits."""
        n = len(last_visit_s)
        cells = np.arange(n)
        untouched = model.held(cells, last_visit_s, np.full(n, end))
        total = np.full(len(plans), untouched.sum())
        for k in range(self.depth):
            cell_k, t_k = plans[:, k], arrivals[k]
            last_of_cell = ~np.isnan(t_k)
            for later, t_later in zip(plans.T[k + 1:], arrivals[k + 1:], strict=True):
                last_of_cell &= ~((later == cell_k) & ~np.isnan(t_later))
            safe = np.where(last_of_cell, cell_k, 0)
            emptied = np.where(hovering & (safe == final), end, np.where(last_of_cell, t_k, end))
            change = model.held(safe, emptied, np.full(len(plans), end)) - untouched[safe]
            total += np.where(last_of_cell, change, 0.0)
        return total
