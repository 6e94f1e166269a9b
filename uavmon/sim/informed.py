"""The informed reference: `freshness` planning that knows the present, not the future.

The clairvoyant (`sim.clairvoyant`) knows every event, past and to come. An honest planner
knows only what its visits handed over. Between the two sits what a planner could know at
best by looking: what every cluster head holds *now*. `InformedPlanner` is `freshness` with
that knowledge — the true contents of every head up to the present instant (`BufferOracle`),
and for what comes after it the rates it learnt from its visits, as `freshness` has them.

It CHEATS too, less: it sees every head at once, live, which no UAV does. What it gets
against the clairvoyant, the same planning with the future added, says how much of the
clairvoyant's VoI is foresight, which no visits-only planner can have. Like the clairvoyant
it is a reference, never a planner: only `sim.references` builds it (`--reference informed`).
"""

from __future__ import annotations

import numpy as np

from uavmon.planners.freshness import FreshnessPlanner
from uavmon.planners.lookahead import BufferModel
from uavmon.planners.rates import ExpectedBuffers
from uavmon.sim.clairvoyant import ClairvoyantPlanner
from uavmon.sim.oracle import OracleView


class PresentView:
    """`BufferModel`: the true buffers up to `now_s`, the expected ones after it."""

    def __init__(self, truth: OracleView, expected: ExpectedBuffers) -> None:
        self.truth = truth
        self.expected = expected
        self.now_s = truth.now_s

    def held(self, cells: np.ndarray, since_s: np.ndarray, at_s: np.ndarray) -> np.ndarray:
        at = np.asarray(at_s, dtype=float)
        since = np.asarray(since_s, dtype=float)
        known = self.truth.held_until(cells, since, at, self.now_s)
        return known + self.expected.held(cells, np.maximum(since, self.now_s), at)

    def hovered(self, cells: np.ndarray, from_s: np.ndarray, to_s: np.ndarray) -> np.ndarray:
        # a hover starts now or later: what it collects is still to come, so expected
        return self.expected.hovered(cells, np.maximum(np.asarray(from_s, dtype=float), self.now_s), to_s)


class InformedPlanner(ClairvoyantPlanner):
    """Same plans and final sweep as `freshness`, valued with the true present buffers."""

    name = "informed"

    def buffer_model(self, now_s: float) -> BufferModel:
        expected = FreshnessPlanner.buffer_model(self, now_s)  # the rates, as freshness has them
        assert isinstance(expected, ExpectedBuffers)
        return PresentView(self.oracle.at(now_s), expected)

    def sweep_targets(self, now_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As `freshness`'s, with each head's events until now counted, not estimated."""
        end = now_s if self.mission_end_s is None else max(self.mission_end_s, now_s)
        prior = self.rates.pooled_prior()
        events_per_s, _ = self.rates.rates(now_s, prior)
        waiting = self.oracle.waiting(self.rates.last_visit_s, now_s) + events_per_s * (end - now_s)
        return np.flatnonzero(waiting >= self.settings.sweep_min_events), events_per_s, waiting
