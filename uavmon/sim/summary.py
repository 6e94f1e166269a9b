"""Many runs of one planner, summarised into the result JSON's object (DESIGN.md).

- `{mean, std}`: over runs; std is the sample standard deviation (ddof = 1), 0 for one run.
- `voi_curve`: the mean over runs of each run's cumulative VoI per hour (entry h: by the end
  of hour h + 1); `voi_curve_std` its sample std.
- `delay_minutes`: over every event collected in all runs, pooled (the paper's box plots);
  quartiles by linear interpolation (numpy's default). Null when nothing was collected.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uavmon.sim.metrics import RunMetrics


def mean_std(values: Sequence[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    std = float(arr.std(ddof=1)) if len(arr) > 1 else 0.0
    return {"mean": float(arr.mean()), "std": std}


def delay_summary(delays_min: np.ndarray) -> dict[str, float | int | None]:
    if len(delays_min) == 0:
        return {"count": 0, "median": None, "q1": None, "q3": None, "mean": None, "min": None, "max": None}
    q1, median, q3 = np.percentile(delays_min, [25, 50, 75])
    return {"count": len(delays_min), "median": float(median), "q1": float(q1), "q3": float(q3),
            "mean": float(delays_min.mean()), "min": float(delays_min.min()), "max": float(delays_min.max())}


def pooled_delays(runs: Sequence[RunMetrics]) -> np.ndarray:
    return np.concatenate([r.delays_min for r in runs]) if runs else np.zeros(0)


def summarise(planner: str, runs: Sequence[RunMetrics], parameters: dict[str, Any]) -> dict[str, Any]:
    """The result object of one planner."""
    if not runs:
        raise ValueError("summarise needs at least one run")
    generated = runs[0].events_generated
    curves = np.array([r.voi_curve for r in runs])
    result = {
        "planner": planner,
        "runs": len(runs),
        "voi_total": mean_std([r.voi_total for r in runs]),
        "voi_curve": np.mean(curves, axis=0).tolist(),
        "voi_curve_std": (np.std(curves, axis=0, ddof=1) if len(runs) > 1 else 0.0 * curves[0]).tolist(),
        "events_generated": generated,
        "events_collected": mean_std([r.events_collected for r in runs]),
        "collected_fraction": mean_std([r.events_collected / generated if generated else 0.0 for r in runs]),
        "delay_minutes": delay_summary(pooled_delays(runs)),
        "encounters": mean_std([r.encounters for r in runs]),
        "encounter_episodes": mean_std([r.encounter_episodes for r in runs]),
        "visits": mean_std([r.visits for r in runs]),
        "per_run": [
            {"run": k, "voi_total": r.voi_total, "events_collected": r.events_collected,
             "encounters": r.encounters, "encounter_episodes": r.encounter_episodes, "visits": r.visits}
            for k, r in enumerate(runs)
        ],
        "parameters": parameters,
    }
    return _with_endurance(result, runs)


def _with_endurance(result: dict[str, Any], runs: Sequence[RunMetrics]) -> dict[str, Any]:
    """Add flights, hours on the ground and energy used, for runs on a battery (the paper's
    UAV's results stay exactly as they were)."""
    stats = [r.endurance for r in runs]
    if any(s is None for s in stats):
        return result
    per = [{"flights": s.flights, "ground_hours": s.ground_s / 3600.0, "energy_wh": s.energy_wh}
           for s in stats if s is not None]
    out: dict[str, Any] = {}
    for key, value in result.items():
        if key == "per_run":
            for name in ("flights", "ground_hours", "energy_wh"):
                out[name] = mean_std([p[name] for p in per])
            value = [run | p for run, p in zip(value, per, strict=True)]
        out[key] = value
    return out
