"""The two references printed beside a comparison of planners (`--reference`).

- `bound`: A × events — every event collected the instant it happens, the VoI no planner
  can exceed (Σ IR of the events up to the horizon; with the paper's IR = A = 10 for every
  event, 10 × the number of events).
- `clairvoyant`: `ClairvoyantPlanner`, which is handed the truth about every buffer
  (`BufferOracle`) by this module. It cheats, and its rows are labelled so.

Both come as result objects shaped like a planner's (`summary.summarise`), marked with
`"reference": true` and a `"note"` saying what they are.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavmon.planners.freshness import FreshnessSettings
from uavmon.sim.batch import run_seed
from uavmon.sim.clock import hours_spanned
from uavmon.sim.engine import fly
from uavmon.sim.metrics import RunMetrics, flight_metrics
from uavmon.sim.oracle import BufferOracle
from uavmon.sim.scenario import Scenario
from uavmon.sim.summary import delay_summary, mean_std, summarise

REFERENCES: dict[str, str] = {
    "bound": "A × events: every event collected the instant it happens (no planner can do better)",
    "clairvoyant": "CHEATS: knows what every cluster head holds and will hold; a yardstick, not a planner",
}


def voi_bound(scenario: Scenario) -> float:
    """Σ IR of the events up to the horizon (each at its full value A = IR)."""
    ev = scenario.events
    return float(ev.ir[ev.t_s <= scenario.horizon_s].sum())


def bound_summary(scenario: Scenario, parameters: dict[str, Any]) -> dict[str, Any]:
    """The bound as a result object: everything collected at once, zero delay."""
    ev = scenario.events
    happened = ev.t_s <= scenario.horizon_s
    n_hours = hours_spanned(scenario.horizon_s)
    hour = np.clip(np.ceil(ev.t_s[happened] / 3600.0).astype(np.int64) - 1, 0, n_hours - 1)
    curve = np.cumsum(np.bincount(hour, weights=ev.ir[happened], minlength=n_hours))
    generated = int(happened.sum())
    total = voi_bound(scenario)
    return {
        "planner": "bound", "reference": True, "note": REFERENCES["bound"], "runs": 1,
        "voi_total": {"mean": total, "std": 0.0}, "voi_curve": curve.tolist(),
        "voi_curve_std": [0.0] * n_hours, "events_generated": generated,
        "events_collected": mean_std([generated]),
        "collected_fraction": mean_std([1.0 if generated else 0.0]),
        "delay_minutes": delay_summary(np.zeros(generated)),
        "encounters": None, "encounter_episodes": None, "visits": None, "per_run": [],
        "parameters": parameters,
    }


def clairvoyant_once(scenario: Scenario, seed: int, run_index: int,
                     settings: FreshnessSettings | None = None) -> RunMetrics:
    """One run of the clairvoyant reference (it draws no random numbers; the seed is kept
    for the same run bookkeeping as the planners)."""
    from uavmon.sim.clairvoyant import ClairvoyantPlanner

    settings = settings or FreshnessSettings()
    planner = ClairvoyantPlanner(scenario.params, BufferOracle(scenario, settings.late_worth), settings)
    log = fly(scenario, planner, run_seed(seed, run_index))
    return flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, scenario.tracks,
                          scenario.events, scenario.horizon_s, scenario.params, scenario.encounter_index)


def clairvoyant_summary(scenario: Scenario, runs: int, seed: int, parameters: dict[str, Any],
                        settings: FreshnessSettings | None = None) -> tuple[dict[str, Any], np.ndarray]:
    """The clairvoyant's result object over `runs` runs, and its pooled delays. It draws no
    random numbers and the scenario is the same in every run: it is flown once for all."""
    metrics = [clairvoyant_once(scenario, seed, 0, settings)] * runs
    result = summarise("clairvoyant", metrics, parameters)
    result.update({"reference": True, "note": REFERENCES["clairvoyant"]})
    return result, np.concatenate([m.delays_min for m in metrics])


def parse_reference_list(text: str) -> list[str]:
    """`bound`, `clairvoyant`, `bound,clairvoyant` or `all`."""
    from uavmon.errors import BadInput

    names = list(REFERENCES) if text.strip() == "all" else [r.strip() for r in text.split(",") if r.strip()]
    if not names:
        raise BadInput("--reference: no reference given (choose from bound, clairvoyant, all)")
    for name in names:
        if name not in REFERENCES:
            raise BadInput(f"--reference: unknown reference {name!r} (choose from bound, clairvoyant, all)")
    return list(dict.fromkeys(names))
