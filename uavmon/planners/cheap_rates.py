"""Per-cell event rates that cost almost nothing to learn: the estimates of `rates.CellRates`
(long-run Gamma-Poisson with a prior, and a recency-weighted one that falls back to it),
plus what earlier missions taught (`knowledge.CellKnowledge`), plus *presence*.

Presence: an animal that stays in a cell makes one event per Δt, so the IR of the events in
the `presence_window_s` before a cell's last visit says who was there then; the IR rate
follows that, believed less (e^(−age/`presence_tau_s`)) as the visit ages, and falls back
to the estimate above. A hovering UAV therefore sees a herd leave within about a Δt, where
the recency-weighted rate takes hours to drop.

Why another class: a planner that hovers is told of a visit every round (42,000 of them in
700 h), and most hand over nothing. Here `observe` only notes the visit's time, and keeps
the few visits that carried events for later; the sums are brought up to date in one go
when the planner next plans (`rates`; the few visits in plain Python, the estimates with
numpy). Two facts make that exact:
- a visit hands over everything since the previous one, so a cell's observed history is
  the whole span from 0 to its last visit: the exposure needs no per-visit sum;
- the recency weights e^(−(now − t)/τ) factor as e^((t − t0)/τ) · e^(−(now − t0)/τ), so each
  event's weight is fixed when it is folded in; t0 moves forward now and then so the
  numbers stay in range.
"""

from __future__ import annotations

import math

import numpy as np

from uavmon.planners.base import Visit
from uavmon.planners.knowledge import CellKnowledge

REBASE_TAUS = 30.0  # move t0 once it lies this many time constants behind


class CheapRates:
    """Rates per cell, learned lazily from visits and from remembered missions."""

    def __init__(self, n_cells: int, prior_rate_per_s: float, prior_ir: float, prior_exposure_s: float,
                 recent_tau_s: float, recent_prior_s: float,
                 memory: CellKnowledge | None = None, presence_window_s: float = 0.0,
                 presence_tau_s: float = 0.0) -> None:
        if min(prior_exposure_s, recent_tau_s, recent_prior_s) <= 0 or prior_rate_per_s < 0:
            raise ValueError("rate priors and time constants must be positive")
        self.prior_rate_per_s = prior_rate_per_s
        self.prior_ir = prior_ir
        self.prior_exposure_s = prior_exposure_s
        self.tau = recent_tau_s
        self.recent_prior_s = recent_prior_s
        self.memory = memory if memory is not None else CellKnowledge.empty(n_cells)
        self.last_visit_s = np.zeros(n_cells)  # this mission: observed from 0 up to here
        self._last = [0.0] * n_cells  # the same, as a list the hot path writes cheaply
        self._stale = False
        self.folds = 0  # folds that brought visits: the estimates change only with it (and time)
        self.events = np.zeros(n_cells)  # this mission's
        self.ir_seen = np.zeros(n_cells)
        self._t0 = 0.0
        self._w_events = np.zeros(n_cells)  # Σ e^((t − t0)/τ) over this mission's events
        self._w_ir = np.zeros(n_cells)
        self._pending: list[Visit] = []
        self._exposure_base = prior_exposure_s + self.memory.exposure_s
        # Presence: the events in the window before each cell's last visit (IR per second of it in
        # `_window_rate`, below).
        self.presence_window_s = presence_window_s
        self.presence_tau_s = presence_tau_s
        self._changed: set[int] = set()
        self._window: list[list[tuple[float, float]]] = [[] for _ in range(n_cells)]
        # What `ir_rates` needs per cell, changed only where a fold brings visits: the long-run
        # IR rate times the recent prior's weight, e^((last − t0)/τ), e^((last − t0)/τ_presence)
        # and the presence window's IR rate. Time then enters as three scalars.
        self._rebase_s = REBASE_TAUS * (min(recent_tau_s, presence_tau_s) if presence_tau_s > 0
                                        else recent_tau_s)
        self._prior_ir_events = prior_rate_per_s * prior_exposure_s * prior_ir
        self._long_ir_weighted = ((self._prior_ir_events + self.memory.ir) / self._exposure_base
                                  * recent_prior_s)
        self._at_visit = np.ones(n_cells)
        self._at_visit_presence = np.ones(n_cells)
        self._window_rate = np.zeros(n_cells)
        self._pooled: tuple[int, tuple[float, float]] | None = None  # (folds, `pooled_prior`)

    # -- learning (the hot path) -----------------------------------------------------------
    def observe(self, visit: Visit) -> None:
        self._last[visit.cell] = visit.arrival_s
        self._stale = True
        self._changed.add(visit.cell)
        if len(visit.event_times_s):
            self._pending.append(visit)

    def has_news(self) -> bool:
        """Did a visit bring events since the last fold?"""
        return bool(self._pending)

    def fold(self) -> None:
        """Bring the arrays up to date with the visits observed since the last fold."""
        if not self._stale:
            return
        self._stale = False
        self.folds += 1
        changed, self._changed = self._changed, set()
        last, last_visit_s = self._last, self.last_visit_s
        for j in changed:  # the cells visited since the last fold (a few: cheaper than a copy)
            last_visit_s[j] = last[j]
        if changed:  # keeps e^((last − t0)/τ) in range however long the planner was not asked
            self._rebase(max(last[j] for j in changed))
        pending, self._pending = self._pending, []
        if self.presence_window_s > 0:
            self._fold_presence(pending, changed)
        if pending:
            self._fold_events(pending)
        self._fold_rate_terms(changed)

    def _fold_events(self, pending: list[Visit]) -> None:
        t0, tau, exp = self._t0, self.tau, math.exp
        weights = [exp((t - t0) / tau) for v in pending for t in v.event_times_s.tolist()]
        # this fold's sums per cell, in the order numpy's bincount would add them, then
        # added in: a fold brings a few visits, so plain Python costs less than numpy calls
        added: dict[int, list[float]] = {}
        k = 0
        for v in pending:
            sums = added.setdefault(v.cell, [0.0, 0.0, 0.0, 0.0])
            for ir in v.event_irs.tolist():
                w = weights[k]
                k += 1
                sums[0] += 1.0
                sums[1] += ir
                sums[2] += w
                sums[3] += w * ir
        events, ir_seen, w_events, w_ir = self.events, self.ir_seen, self._w_events, self._w_ir
        for c, (n_events, ir_sum, w_sum, w_ir_sum) in added.items():
            events[c] += n_events
            ir_seen[c] += ir_sum
            w_events[c] += w_sum
            w_ir[c] += w_ir_sum

    def _fold_rate_terms(self, changed: set[int]) -> None:
        """`ir_rates`' per-cell terms of the cells visited since the last fold."""
        t0, tau, ptau = self._t0, self.tau, self.presence_tau_s
        last, ir_seen, memory_ir, base = self._last, self.ir_seen, self.memory.ir, self._exposure_base
        weighted, at_visit, at_visit_p = self._long_ir_weighted, self._at_visit, self._at_visit_presence
        for j in changed:
            weighted[j] = ((self._prior_ir_events + memory_ir[j] + ir_seen[j]) / (base[j] + last[j])
                           * self.recent_prior_s)
            at_visit[j] = math.exp((last[j] - t0) / tau)
            if ptau > 0:
                at_visit_p[j] = math.exp((last[j] - t0) / ptau)

    def _fold_presence(self, pending: list[Visit], changed: set[int]) -> None:
        for v in pending:
            self._window[v.cell].extend(zip(v.event_times_s.tolist(), v.event_irs.tolist(), strict=True))
        windows, width = self._window, self.presence_window_s
        for j in changed:
            if not windows[j]:  # nothing seen there lately: its sums are already 0
                continue
            since = self._last[j] - width
            kept = [e for e in windows[j] if e[0] > since]
            windows[j] = kept
            self._window_rate[j] = sum(ir for _, ir in kept) / width

    def _rebase(self, now_s: float) -> None:
        if now_s - self._t0 > self._rebase_s:
            gone = now_s - self._t0
            shift = math.exp(-gone / self.tau)
            self._w_events *= shift
            self._w_ir *= shift
            self._at_visit *= shift
            if self.presence_tau_s > 0:
                self._at_visit_presence *= math.exp(-gone / self.presence_tau_s)
            self._t0 = now_s

    # -- estimates -----------------------------------------------------------------------
    def long_run_rates(self, prior: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(events per second, IR per second) over all history, remembered missions included."""
        self.fold()
        rate, prior_s = (self.prior_rate_per_s, self.prior_exposure_s) if prior is None else prior
        m = self.memory
        exposure = prior_s + m.exposure_s + self.last_visit_s
        prior_events = rate * prior_s
        return ((prior_events + m.events + self.events) / exposure,
                (prior_events * self.prior_ir + m.ir + self.ir_seen) / exposure)

    def rates(self, now_s: float, prior: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(events per second, IR per second) expected in each cell at `now_s`."""
        self.fold()
        self._rebase(now_s)
        long_events, long_ir = self.long_run_rates(prior)
        to_now = math.exp(-(now_s - self._t0) / self.tau)
        tau = self.tau
        # ∫ over the observed span [0, last] of e^(−(now − t)/τ) dt
        exposure = tau * (np.exp(-np.maximum(now_s - self.last_visit_s, 0.0) / tau) - math.exp(-now_s / tau))
        w = self.recent_prior_s
        total = w + exposure
        return ((long_events * w + self._w_events * to_now) / total,
                (long_ir * w + self._w_ir * to_now) / total)

    def ir_rates(self, now_s: float) -> np.ndarray:
        """IR per second expected in each cell at `now_s` (the second half of `rates` with the
        optimistic prior). Planners ask for it thousands of times, so the per-cell terms are
        kept up to date by `fold` and time enters as scalars: nine numpy calls.

        With since = last − now: the recent exposure τ·(e^(since/τ) − e^(−now/τ)) is
        e^((last − t0)/τ)·τe^(−(now − t0)/τ) − τe^(−now/τ); the recent IR sum decays by the same
        e^(−(now − t0)/τ); presence is believed e^(since/τ_p) = e^((last − t0)/τ_p)·e^(−(now − t0)/τ_p)."""
        self.fold()
        self._rebase(now_s)
        tau, t0 = self.tau, self._t0
        to_now = math.exp(-(now_s - t0) / tau)
        total = self._at_visit * (tau * to_now)
        total += self.recent_prior_s - tau * math.exp(-now_s / tau)
        rate = self._w_ir * to_now
        rate += self._long_ir_weighted
        rate /= total
        if self.presence_window_s <= 0:
            return rate
        still = self._at_visit_presence * math.exp(-(now_s - t0) / self.presence_tau_s)
        return rate + still * (self._window_rate - rate)

    def pooled_prior(self) -> tuple[float, float]:
        """(rate per second, exposure seconds): a Gamma prior fitted by moments to the cells
        seen so far, memory included (as `CellRates.pooled_prior`). It changes only with a fold,
        and the final sweep asks at every decision near the end: kept until the next fold."""
        self.fold()
        if self._pooled is not None and self._pooled[0] == self.folds:
            return self._pooled[1]
        self._pooled = (self.folds, self._fit_pooled_prior())
        return self._pooled[1]

    def _fit_pooled_prior(self) -> tuple[float, float]:
        exposure_all = self.memory.exposure_s + self.last_visit_s
        seen = exposure_all > 0
        exposure = exposure_all[seen]
        if not exposure.size:
            return self.prior_rate_per_s, self.prior_exposure_s
        counts = (self.memory.events + self.events)[seen]
        total = float(exposure.sum())
        mean = float(counts.sum()) / total
        if mean <= 0:
            return 0.0, self.prior_exposure_s
        spread = float((exposure * (counts / exposure - mean) ** 2).sum()) / total
        between = spread - mean * exposure.size / total
        shape = float(np.clip(mean * mean / between, 0.05, 10.0)) if between > 0 else 10.0
        return mean, shape / mean

    def expected_waiting(self, now_s: float, prior: tuple[float, float] | None = None) -> np.ndarray:
        """Events each head is expected to hold at `now_s` (since its last visit)."""
        self.fold()
        wait = np.maximum(now_s - self.last_visit_s, 0.0)
        events, _ = self.rates(now_s, prior)
        return events * wait

    def knowledge(self) -> CellKnowledge:
        """The remembered missions plus this one."""
        self.fold()
        return self.memory.plus(self.events, self.ir_seen, self.last_visit_s.copy())
