"""Per-cell event rates learned from visits: what a planner may know of the world.

A visit to a cell hands over every event since the previous visit, so the planner knows each
cell's complete event history up to its last visit, and nothing after it. From that history
each cell gets two Gamma-Poisson rate estimates (events per second, and IR per second):

- long-run: all of the cell's history, with an optimistic prior (`prior_rate_per_s` over
  `prior_exposure_s`, by default one animal staying in the cell: 1/Δt). A cell never seen
  keeps the prior, so it is worth a look; one that stays empty fades towards zero.
- recent: the history weighted by e^(-age / `recent_tau_s`), with the long-run rate as its
  prior (worth `recent_prior_s` of exposure). Animals move, so what a cell held hours ago
  says less about now: as its last visit ages the recent estimate returns to the long-run
  one.

All arrays are indexed by cell. Times are seconds on the flight clock (t = 0 the start).
"""

from __future__ import annotations

import numpy as np

from uavmon.planners.base import Visit


class CellRates:
    """Event counts and exposure per cell, and the rates they imply at a given time."""

    def __init__(self, n_cells: int, prior_rate_per_s: float, prior_ir: float, prior_exposure_s: float,
                 recent_tau_s: float, recent_prior_s: float) -> None:
        if min(prior_exposure_s, recent_tau_s, recent_prior_s) <= 0 or prior_rate_per_s < 0:
            raise ValueError("rate priors and time constants must be positive")
        self.prior_rate_per_s = prior_rate_per_s
        self.prior_ir = prior_ir
        self.prior_exposure_s = prior_exposure_s
        self.recent_tau_s = recent_tau_s
        self.recent_prior_s = recent_prior_s
        self.last_visit_s = np.zeros(n_cells)  # observed up to here (0: nothing seen yet)
        self.events = np.zeros(n_cells)  # all events seen
        self.ir_seen = np.zeros(n_cells)  # their IR sum
        # Recency-weighted sums, referred to the last visit: counts, IR, exposure seconds.
        self._recent_events = np.zeros(n_cells)
        self._recent_ir = np.zeros(n_cells)
        self._recent_exposure = np.zeros(n_cells)

    def observe(self, visit: Visit) -> None:
        """Take in one handover: the cell's events since its previous visit, and that none
        happened otherwise."""
        j, now = visit.cell, visit.arrival_s
        since = self.last_visit_s[j]
        if now < since:
            raise ValueError(f"visit to cell {j} at {now} s is before its previous visit at {since} s")
        tau = self.recent_tau_s
        fade = np.exp(-(now - since) / tau)
        weights = np.exp(-(now - visit.event_times_s) / tau)
        self._recent_events[j] = self._recent_events[j] * fade + weights.sum()
        self._recent_ir[j] = self._recent_ir[j] * fade + float(weights @ visit.event_irs)
        self._recent_exposure[j] = self._recent_exposure[j] * fade + tau * (1.0 - fade)
        self.events[j] += visit.n_events
        self.ir_seen[j] += visit.ir_sum
        self.last_visit_s[j] = now

    def pooled_prior(self) -> tuple[float, float]:
        """(rate per second, exposure seconds): a Gamma prior fitted to the cells seen so far
        by moments (empirical Bayes). Animals keep to few cells, so the rates spread widely
        and the fitted prior is weak: a cell seen empty for long soon counts as quiet."""
        seen = self.last_visit_s > 0
        exposure = self.last_visit_s[seen]
        if not exposure.size:
            return self.prior_rate_per_s, self.prior_exposure_s
        total = float(exposure.sum())
        mean = float(self.events[seen].sum()) / total
        if mean <= 0:
            return 0.0, self.prior_exposure_s
        spread = float((exposure * (self.events[seen] / exposure - mean) ** 2).sum()) / total
        between = spread - mean * exposure.size / total  # less the Poisson noise of each estimate
        shape = float(np.clip(mean * mean / between, 0.05, 10.0)) if between > 0 else 10.0
        return mean, shape / mean

    def long_run_rates(self, prior: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(events per second, IR per second) over each cell's whole history, prior included:
        the optimistic one, or a (rate per second, exposure seconds) given."""
        rate, prior_s = (self.prior_rate_per_s, self.prior_exposure_s) if prior is None else prior
        exposure = prior_s + self.last_visit_s
        prior_events = rate * prior_s
        return ((prior_events + self.events) / exposure,
                (prior_events * self.prior_ir + self.ir_seen) / exposure)

    def rates(self, now_s: float | np.ndarray,
              prior: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(events per second, IR per second) expected in each cell at `now_s`."""
        fade = np.exp(-np.maximum(now_s - self.last_visit_s, 0.0) / self.recent_tau_s)
        long_events, long_ir = self.long_run_rates(prior)
        w = self.recent_prior_s
        exposure = w + self._recent_exposure * fade
        return ((long_events * w + self._recent_events * fade) / exposure,
                (long_ir * w + self._recent_ir * fade) / exposure)

    def expected_waiting(self, now_s: float, prior: tuple[float, float] | None = None) -> np.ndarray:
        """Events each cell's head is expected to hold at `now_s` (since its last visit), at
        the rate expected half-way through the wait."""
        wait = np.maximum(now_s - self.last_visit_s, 0.0)
        events, _ = self.rates(self.last_visit_s + wait / 2.0, prior)
        return events * wait


class ExpectedBuffers:
    """The worth a head is expected to hold, from value rates (IR per second) that stay
    constant over a short plan. A sighting collected t after it happened is worth
    IR·((1 − f)·e^(−B·t) + f): the paper's VoI, plus a floor f (`late_worth`) for a sighting
    that arrives late but arrives. Events arrive at rate ρ, so a head emptied τ ago holds
    (1 − f)·ρ·(1 − e^(−B·τ))/B + f·ρ·τ. Hovering collects each round's arrivals at the round's
    end: per round ρ·round·((1 − f)·(1 − e^(−B·round))/(B·round) + f)."""

    def __init__(self, ir_rates_per_s: np.ndarray, b_per_s: float, round_s: float,
                 late_worth: float = 0.0) -> None:
        self.ir_rates_per_s = ir_rates_per_s
        self.b_per_s = b_per_s
        self.late_worth = late_worth
        x = b_per_s * round_s
        fresh = 1.0 if x == 0 else -np.expm1(-x) / x
        self._hover_keep = (1.0 - late_worth) * fresh + late_worth

    def held(self, cells: np.ndarray, since_s: np.ndarray, at_s: np.ndarray) -> np.ndarray:
        wait = np.maximum(at_s - since_s, 0.0)
        rho = self.ir_rates_per_s[cells]
        b, f = self.b_per_s, self.late_worth
        decayed = wait if b == 0 else -np.expm1(-b * wait) / b
        return rho * ((1.0 - f) * decayed + f * wait)

    def hovered(self, cells: np.ndarray, from_s: np.ndarray, to_s: np.ndarray) -> np.ndarray:
        return self.ir_rates_per_s[cells] * np.maximum(to_s - from_s, 0.0) * self._hover_keep
