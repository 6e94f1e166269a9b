"""The truth about the cluster heads, for the clairvoyant reference only.

`BufferOracle` reads the scenario's event table: what every head holds now and will hold at
any later time. No honest planner gets one (they see `Visit`s only); the simulator hands it
to the clairvoyant reference explicitly (`sim.references`). Its answers use the same
interface as a planner's beliefs (`lookahead.BufferModel`), so the clairvoyant plans exactly
as `freshness` does, with the truth in place of estimates.

Events of a cell at or before its last visit have been handed over (a handover takes every
event up to its instant), so "held at `at_s` since `since_s`" is the cell's events in
(since_s, at_s], each worth IR·((1 − f)·e^(−B·wait) + f) at `at_s`.
"""

from __future__ import annotations

import numpy as np

from uavmon.sim.scenario import Scenario

AHEAD_S = 12 * 3600.0  # how far ahead of now `OracleView.held` may be asked


class BufferOracle:
    """Every event of every head, searchable by (cell, time)."""

    def __init__(self, scenario: Scenario, late_worth: float = 0.0) -> None:
        params = scenario.params
        self.b_per_s = params.voi_b_per_min / 60.0
        self.round_s = params.round_s
        self.late_worth = late_worth
        buffers = scenario.cell_buffers
        self.n_cells = len(buffers)
        self.times = np.concatenate([b[1] for b in buffers]) if buffers else np.zeros(0)
        self.irs = np.concatenate([b[2] for b in buffers]) if buffers else np.zeros(0)
        self.cells = np.repeat(np.arange(self.n_cells), [len(b[1]) for b in buffers])
        span = float(self.times.max() - self.times.min()) + 1.0 if len(self.times) else 1.0
        self._t0, self._span = (float(self.times.min()) if len(self.times) else 0.0), 4.0 * span + 1e6
        self._keys = self._key(self.cells, self.times)  # sorted: cell, then time
        # Hovering collects an event at the end of the round it happens in.
        wait = np.ceil(self.times / self.round_s) * self.round_s - self.times
        hover_worth = self.irs * ((1.0 - late_worth) * np.exp(-self.b_per_s * wait) + late_worth)
        self._hover_cum = np.concatenate(([0.0], np.cumsum(hover_worth)))
        self._ir_cum = np.concatenate(([0.0], np.cumsum(self.irs)))
        self._count_cum = np.arange(len(self.times) + 1, dtype=float)

    def _key(self, cells: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        t = np.clip(np.asarray(t_s, dtype=float) - self._t0, -self._span / 4, self._span / 2)
        return np.asarray(cells, dtype=float) * self._span + t

    def _upto(self, cells: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """Index just past each cell's last event at or before t_s."""
        return np.searchsorted(self._keys, self._key(cells, t_s), side="right")

    def at(self, now_s: float) -> OracleView:
        """The buffers as seen from `now_s`: a `BufferModel` for plans made now."""
        return OracleView(self, now_s)

    def waiting(self, last_visit_s: np.ndarray, at_s: float) -> np.ndarray:
        """Events each head will hold at `at_s`, given the last visits."""
        cells = np.arange(self.n_cells)
        lo = self._upto(cells, last_visit_s)
        hi = self._upto(cells, np.full(self.n_cells, at_s))
        return np.maximum(hi - lo, 0).astype(float)


class OracleView:
    """`BufferModel` over the true events, with decay weights referred to one instant."""

    def __init__(self, oracle: BufferOracle, now_s: float) -> None:
        self.oracle = oracle
        self.now_s = now_s
        o = oracle
        # Worth referred to now, e^(B·(t − now)): older events underflow to 0, as their
        # decayed value does; events beyond AHEAD_S are left out so the sums stay finite.
        ahead = o.times - now_s <= AHEAD_S
        rel = np.where(ahead, o.b_per_s * (o.times - now_s), -np.inf)
        self._fresh_cum = np.concatenate(([0.0], np.cumsum(o.irs * np.exp(rel))))

    def held(self, cells: np.ndarray, since_s: np.ndarray, at_s: np.ndarray) -> np.ndarray:
        return self.held_until(cells, since_s, at_s, np.inf)

    def held_until(self, cells: np.ndarray, since_s: np.ndarray, at_s: np.ndarray,
                   until_s: float) -> np.ndarray:
        """`held`, counting only the events up to `until_s` (those after it left out)."""
        o = self.oracle
        if np.any(np.asarray(at_s) - self.now_s > AHEAD_S):
            raise ValueError(f"the oracle values buffers at most {AHEAD_S / 3600:g} h ahead")
        lo = o._upto(cells, since_s)
        hi = np.maximum(o._upto(cells, np.minimum(at_s, until_s)), lo)
        decay = np.exp(-o.b_per_s * (np.asarray(at_s, dtype=float) - self.now_s))
        fresh = decay * (self._fresh_cum[hi] - self._fresh_cum[lo])
        late = o._ir_cum[hi] - o._ir_cum[lo]
        return (1.0 - o.late_worth) * fresh + o.late_worth * late

    def hovered(self, cells: np.ndarray, from_s: np.ndarray, to_s: np.ndarray) -> np.ndarray:
        o = self.oracle
        lo = o._upto(cells, from_s)
        hi = np.maximum(o._upto(cells, to_s), lo)
        return o._hover_cum[hi] - o._hover_cum[lo]
