"""The references printed beside a comparison of planners (`--reference`).

- `bound`: A × events — every event collected the instant it happens, the VoI no planner
  can exceed (Σ IR of the events up to the horizon; with the paper's IR = A = 10 for every
  event, 10 × the number of events).
- `clairvoyant`: `ClairvoyantPlanner`, which is handed the truth about every buffer
  (`BufferOracle`) by this module. It cheats, and its rows are labelled so.
- `informed`: `InformedPlanner`, `freshness` handed the truth about every buffer *now* (not
  what is to come): against the clairvoyant, the same planning with the future added, it
  says how much of the clairvoyant's VoI is foresight. It cheats too, and is labelled so.
- `relaxation`: `sim.relaxation`'s Lagrangian bounds (one cell per window of the shortest
  leg; and, where affordable, one cell per round with every arrival's approach): no flight
  exceeds it, at any size, and it is below A × events.
- `optimum`: `sim.optimum`'s exact best flight with full knowledge of the events, replayed
  through `engine.fly` (so its row is measured like a planner's); only on instances small
  enough to solve (`optimum.TooLarge` otherwise).

All come as result objects shaped like a planner's (`summary.summarise`), marked with
`"reference": true` and a `"note"` saying what they are.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavmon.model.vehicle import VehicleProfile
from uavmon.planners.freshness import FreshnessSettings
from uavmon.sim.batch import run_seed, vehicle_metrics
from uavmon.sim.clock import hours_spanned
from uavmon.sim.engine import fly
from uavmon.sim.metrics import RunMetrics, flight_metrics
from uavmon.sim.oracle import BufferOracle
from uavmon.sim.scenario import Scenario
from uavmon.sim.summary import delay_summary, mean_std, summarise

REFERENCES: dict[str, str] = {
    "bound": "A × events: every event collected the instant it happens (no planner can do better)",
    "clairvoyant": "CHEATS: knows what every cluster head holds and will hold; a yardstick, not a planner",
    "informed": "CHEATS, less: knows what every cluster head holds now, not what it will hold; "
                "freshness's planning, as the clairvoyant's: their difference is foresight",
    "relaxation": "upper bound: at most one cell hands over per window of the shortest leg, priced "
                  "(Lagrangian relaxation); no flight can do better, nor collect more events than "
                  "it counts (those that arrive where no flight can still fetch them left out)",
    "optimum": "exact: the best flight knowing every event (dynamic programme over decision epochs), "
               "replayed through the simulator; only where small enough to solve",
}
FLIGHTLESS = ("bound", "relaxation")  # references with no flight (no curve worth plotting)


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


def reference_planner(scenario: Scenario, name: str = "clairvoyant",
                      settings: FreshnessSettings | None = None):
    """The clairvoyant's (or with `name="informed"` the informed reference's) planner for
    `scenario`, handed its oracle: for a caller that needs the flight, not only its metrics."""
    from uavmon.sim.clairvoyant import ClairvoyantPlanner
    from uavmon.sim.informed import InformedPlanner

    settings = settings or FreshnessSettings()
    kind = {"clairvoyant": ClairvoyantPlanner, "informed": InformedPlanner}[name]
    return kind(scenario.params, BufferOracle(scenario, settings.late_worth), settings)


def clairvoyant_once(scenario: Scenario, seed: int, run_index: int,
                     settings: FreshnessSettings | None = None,
                     vehicle: VehicleProfile | None = None, *, name: str = "clairvoyant") -> RunMetrics:
    """One run of the clairvoyant reference, or with `name="informed"` of the informed one
    (they draw no random numbers; the seed is kept for the same run bookkeeping as the planners)."""
    planner = reference_planner(scenario, name, settings)
    return vehicle_metrics(scenario, planner, vehicle, run_seed(seed, run_index))


def informed_once(scenario: Scenario, seed: int = 0, run_index: int = 0,
                  settings: FreshnessSettings | None = None,
                  vehicle: VehicleProfile | None = None) -> RunMetrics:
    """One run of the informed reference (`clairvoyant_once`'s planning, the present known)."""
    return clairvoyant_once(scenario, seed, run_index, settings, vehicle, name="informed")


def clairvoyant_summary(scenario: Scenario, runs: int, seed: int, parameters: dict[str, Any],
                        settings: FreshnessSettings | None = None,
                        vehicle: VehicleProfile | None = None, *,
                        name: str = "clairvoyant") -> tuple[dict[str, Any], np.ndarray]:
    """The clairvoyant's (or the informed reference's) result object over `runs` runs (on
    `vehicle`), and its pooled delays. It draws no random numbers and the scenario is the same
    in every run: it is flown once for all."""
    metrics = [clairvoyant_once(scenario, seed, 0, settings, vehicle, name=name)] * runs
    result = summarise(name, metrics, parameters)
    result.update({"reference": True, "note": REFERENCES[name]})
    return result, np.concatenate([m.delays_min for m in metrics])


def relaxation_summary(scenario: Scenario, parameters: dict[str, Any],
                       lower: float | None = None) -> dict[str, Any]:
    """The relaxation bound as a result object (a VoI and nothing a flight would have)."""
    from uavmon.sim.collectable import unavoidable_misses
    from uavmon.sim.relaxation import relaxation_bound

    found = relaxation_bound(scenario, lower=lower)
    generated = int(np.count_nonzero(scenario.events.t_s <= scenario.horizon_s))
    most = generated - unavoidable_misses(scenario)
    return {
        "planner": "relaxation", "reference": True, "note": REFERENCES["relaxation"], "runs": 1,
        "voi_total": {"mean": found.voi, "std": 0.0}, "voi_curve": None, "voi_curve_std": None,
        "events_generated": generated, "events_collected": mean_std([most]),
        "collected_fraction": mean_std([most / generated if generated else 0.0]),
        "delay_minutes": delay_summary(np.zeros(0)),
        "encounters": None, "encounter_episodes": None, "visits": None, "per_run": [],
        "solved": {"method": found.method, "prices": found.prices, "iterations": found.iterations,
                   "at_zero_prices": found.first},
        "parameters": parameters,
    }


def optimum_once(scenario: Scenario, max_states: int | None = None) -> tuple[RunMetrics, dict[str, Any]]:
    """Solve the optimum, fly it through the simulator, and check both count the same VoI.

    Raises `optimum.TooLarge` when the instance is beyond `max_states`."""
    from uavmon.sim.optimum import DEFAULT_MAX_STATES, ReplayPlanner, solve_optimum

    found = solve_optimum(scenario, max_states or DEFAULT_MAX_STATES)
    log = fly(scenario, ReplayPlanner(found.targets()), run_seed(0, 0))
    metrics = flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, scenario.tracks,
                             scenario.events, scenario.horizon_s, scenario.params, scenario.encounter_index)
    if abs(metrics.voi_total - found.voi) > 1e-6 * max(1.0, found.voi):
        raise RuntimeError(f"the optimum's flight collects {metrics.voi_total} in the simulator, "
                           f"not the {found.voi} it was solved for")
    solved = dict(found.size, hours=scenario.horizon_s / 3600.0, solve_s=round(found.solve_s, 3))
    return metrics, solved


def optimum_summary(scenario: Scenario, parameters: dict[str, Any],
                    max_states: int | None = None) -> tuple[dict[str, Any], np.ndarray]:
    """The optimum's result object (one run: it draws nothing) and its delays."""
    metrics, solved = optimum_once(scenario, max_states)
    result = summarise("optimum", [metrics], parameters)
    result.update({"reference": True, "note": REFERENCES["optimum"], "solved": solved})
    return result, metrics.delays_min


def parse_reference_list(text: str) -> list[str]:
    """Names from REFERENCES, comma-separated, or `all`."""
    from uavmon.errors import BadInput

    names = list(REFERENCES) if text.strip() == "all" else [r.strip() for r in text.split(",") if r.strip()]
    choices = ", ".join([*REFERENCES, "all"])
    if not names:
        raise BadInput(f"--reference: no reference given (choose from {choices})")
    for name in names:
        if name not in REFERENCES:
            raise BadInput(f"--reference: unknown reference {name!r} (choose from {choices})")
    return list(dict.fromkeys(names))
