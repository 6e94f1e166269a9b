"""The clairvoyant reference: `freshness` planning with the truth instead of estimates.

It CHEATS, by design: a `BufferOracle` tells it what every cluster head holds now and will
hold (the trace itself). It is a yardstick for honest planners — how much better planning
could do if it knew where the animals are — never a planner to fly. It is not in the planner
registry: `make_planner` and `--planner` cannot build it; only `sim.references` does, and
only when a user asks for `--reference clairvoyant`.
"""

from __future__ import annotations

import numpy as np

from uavmon.model.params import ModelParams
from uavmon.planners.freshness import FreshnessPlanner, FreshnessSettings
from uavmon.planners.lookahead import BufferModel
from uavmon.sim.oracle import BufferOracle


class ClairvoyantPlanner(FreshnessPlanner):
    """Same plans and final sweep as `freshness`, valued with the true buffers."""

    name = "clairvoyant"

    def __init__(self, params: ModelParams, oracle: BufferOracle,
                 settings: FreshnessSettings | None = None) -> None:
        super().__init__(params, settings)
        if oracle.late_worth != self.settings.late_worth:
            raise ValueError("the oracle must value late sightings as the planner does")
        self.oracle = oracle

    def buffer_model(self, now_s: float) -> BufferModel:
        return self.oracle.at(now_s)

    def sweep_targets(self, now_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cells that will hold an event by the end, ordered by the events they will get."""
        end = self.mission_end_s if self.mission_end_s is not None else now_s
        last = self.rates.last_visit_s
        by_end = self.oracle.waiting(last, end)
        still_coming = by_end - self.oracle.waiting(last, now_s)
        return np.flatnonzero(by_end > 0), still_coming / max(end - now_s, self.params.round_s), by_end
