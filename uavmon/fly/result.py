"""From flight records to the result JSON: `uavmon simulate`'s object, plus the flight's own.

The metrics are the simulator's (`uavmon.sim.flight_metrics`) computed from what the flight
had: its visits and the vehicle's reported path. The object per planner is
`uavmon.sim.summary.summarise`'s, so a script reads `uavmon-fly --json` exactly as it reads
`uavmon simulate --json`; the flight adds `flight` (idle time, decisions, uploads, retries,
wall time, autopilot, ...) and `partial`.

A flight that ended early (Ctrl-C, a lost vehicle) counts up to where it got: its metrics
run to its last visit. The summary is over the complete runs if there are any (the
incomplete one is then under `flight.partial_run`), else over the incomplete run alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from uavmon.fly.handover import id_ranges
from uavmon.fly.records import FlightRecord
from uavmon.sim.metrics import RunMetrics, flight_metrics
from uavmon.sim.scenario import Scenario
from uavmon.sim.summary import mean_std, summarise


def run_metrics(record: FlightRecord, scenario: Scenario) -> RunMetrics | None:
    """The simulator's metrics of one flight (None if it made no visit at all)."""
    if not record.visits or len(record.path_t_s) == 0:
        return None
    if record.complete:
        horizon, index = scenario.horizon_s, scenario.encounter_index
    else:
        horizon, index = max(record.visits[-1].arrival_s, scenario.params.round_s), None
    metrics = flight_metrics(record.visits, record.path_t_s, record.path_x_m, record.path_y_m,
                             scenario.tracks, scenario.events, horizon, scenario.params, index)
    metrics.endurance = record.endurance  # flights, time on the ground, energy: as simulate has them
    return metrics


def event_accounting(record: FlightRecord) -> dict[str, Any]:
    """What the heads handed over against what the flight counted, by event id."""
    counted = set(record.event_ids)
    handed = record.handed_over or set()
    return {"handed_over": len(handed), "counted": len(record.event_ids),
            "counted_twice": len(record.event_ids) - len(counted), "lost": len(handed - counted),
            "counted_not_handed_over": len(counted - handed), "offered_again": record.repeated,
            "handed_over_ids": id_ranges(handed), "counted_ids": id_ranges(record.event_ids)}


def flight_fields(records: Sequence[FlightRecord], vehicle_info: dict[str, Any]) -> dict[str, Any]:
    """What the flights add to the simulator's object."""
    idle = [float(sum(r.idle_s)) for r in records]
    timing = next((r.timing for r in records if r.timing is not None), None)
    return {
        **vehicle_info,
        "runs_completed": sum(1 for r in records if r.complete),
        "idle_s": {"total": float(sum(idle)), "max_wait": max((max(r.idle_s, default=0.0) for r in records),
                                                           default=0.0),
                   "per_run": idle, "waits": sum(sum(1 for x in r.idle_s if x > 0) for r in records)},
        "decisions": mean_std([r.decisions for r in records]) if records else None,
        "uploads": int(sum(r.writes for r in records)),
        "retries": int(sum(r.resends for r in records)),
        "wall_s": {"total": float(sum(r.wall_s for r in records)), "per_run": [r.wall_s for r in records]},
        "short_visits": int(sum(r.short_visits for r in records)),
        "late_arrivals": int(sum(r.late_arrivals for r in records)),
        "restarts": int(sum(r.restarts for r in records)),
        "send_ons": int(sum(r.send_ons for r in records)),
        "recoveries": [recovery for r in records for recovery in r.recoveries],
        "reseats": int(sum(r.reseats for r in records)),
        "offers": int(sum(r.offers for r in records)),
        "events": [event_accounting(r) for r in records],
        "margin_s": None if timing is None else timing.margin_s,
        "cruise_mps": None if timing is None else timing.cruise_mps,
        "ended_by": next((r.ended_by for r in records if r.ended_by), ""),
        "readback": [r.readback for r in records if r.readback is not None],
        "swaps": [r.swaps for r in records],
        "returns_on_battery_report": [r.returns_on_report for r in records],
        "lowest_battery_pct": [r.lowest_battery_pct for r in records],
        "loiter_circle": [r.loiter_circle for r in records],
        "epoch_boot_ms": [r.epoch_boot_ms for r in records],
    }


def planner_result(planner: str, records: Sequence[FlightRecord], scenario: Scenario,
                   parameters: dict[str, Any], vehicle_info: dict[str, Any]) -> dict[str, Any]:
    """The result object of one planner's flights (see the module docstring)."""
    complete = [r for r in records if r.complete]
    partial = [r for r in records if not r.complete]
    flight = flight_fields(records, vehicle_info)
    metrics = [m for m in (run_metrics(r, scenario) for r in complete) if m is not None]
    if partial:
        partial_metrics = run_metrics(partial[0], scenario)
        if partial_metrics is not None:
            flight["partial_run"] = {
                "run": len(complete), "flight_hours": partial[0].visits[-1].arrival_s / 3600.0,
                "voi_total": partial_metrics.voi_total, "events_collected": partial_metrics.events_collected,
                "visits": partial_metrics.visits}
            if not metrics:
                metrics = [partial_metrics]
    if metrics:
        result = summarise(planner, metrics, parameters)
    else:
        result = {"planner": planner, "runs": 0, "parameters": parameters}
    result["partial"] = bool(partial)
    result["flight"] = flight
    return result


def json_ready(value: Any) -> Any:
    """numpy scalars and arrays as plain JSON values."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
