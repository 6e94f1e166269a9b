"""Per-run metrics from what a real flight also has, so offline and online agree.

Inputs: the visits (each with its arrival time and the times and IRs of the events it
collected), the UAV's path as time-stamped positions, the tracks, the event table and the
horizon. Nothing here knows whether the visits came from `engine.fly` or from a vehicle.

- VoI of an event = IR · e^(−B · delay_min), delay = arrival − event time (eq. 1, 7).
- Only visits at or before the horizon count (a flight may report one more).
- `voi_curve[h]`: cumulative VoI collected by the end of hour h + 1 (t ≤ (h + 1)·3600 s);
  the t = 0 handover falls in the first hour. Its length is ceil(horizon / 1 h).
- `events_generated`: events of the table at or before the horizon.
- Encounters: `encounters.count_encounters` at the end of each whole round.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uavmon.model.events import EventTable
from uavmon.model.params import ModelParams
from uavmon.model.tracks import Tracks
from uavmon.model.voi import voi
from uavmon.planners.base import Visit
from uavmon.sim.clock import HOUR_S, hours_spanned, round_samples
from uavmon.sim.encounters import EncounterIndex, count_encounters


@dataclass(frozen=True)
class EnduranceStats:
    """What one run on a battery did besides collecting: take-offs, time landed, energy."""

    flights: int
    ground_s: float
    energy_wh: float
    lowest_wh: float  # the least the battery held at any point (inf: never had one)


@dataclass
class RunMetrics:
    """The metrics of one run (one planner, one seed)."""

    voi_total: float
    voi_curve: np.ndarray  # cumulative VoI at the end of each hour
    delays_min: np.ndarray  # one per collected event
    events_generated: int
    events_collected: int
    encounters: int  # Σ over rounds of animals within r
    encounter_episodes: int
    visits: int
    endurance: EnduranceStats | None = None  # None: the paper's UAV, which never lands


def flight_metrics(visits: Sequence[Visit], path_t_s: np.ndarray, path_x_m: np.ndarray,
                   path_y_m: np.ndarray, tracks: Tracks, events: EventTable, horizon_s: float,
                   params: ModelParams, encounter_index: EncounterIndex | None = None) -> RunMetrics:
    """Metrics of one flight up to `horizon_s` (see the module docstring for definitions).

    `encounter_index` (built from `tracks` at `clock.round_samples`) may be shared by many flights.
    """
    counted = [v for v in visits if v.arrival_s <= horizon_s]
    n_each = [len(v.event_times_s) for v in counted]
    if counted and sum(n_each):
        arrival = np.repeat([v.arrival_s for v in counted], n_each)
        happened = np.concatenate([v.event_times_s for v in counted])
        irs = np.concatenate([v.event_irs for v in counted])
    else:
        arrival = happened = irs = np.zeros(0)
    delays_min = (arrival - happened) / 60.0
    if np.any(delays_min < 0):
        raise ValueError("a visit handed over an event that had not happened yet")
    values = np.asarray(voi(irs, delays_min, params.voi_b_per_min), dtype=float).reshape(-1)

    n_hours = hours_spanned(horizon_s)
    hour = np.clip(np.ceil(arrival / HOUR_S).astype(np.int64) - 1, 0, n_hours - 1)
    curve = np.cumsum(np.bincount(hour, weights=values, minlength=n_hours))

    enc = count_encounters(path_t_s, path_x_m, path_y_m, tracks, round_samples(horizon_s, params.round_s),
                           params.observe_radius_m, encounter_index)
    return RunMetrics(
        voi_total=float(values.sum()),
        voi_curve=curve,
        delays_min=delays_min,
        events_generated=int(np.count_nonzero(events.t_s <= horizon_s)),
        events_collected=len(values),
        encounters=enc.rounds,
        encounter_episodes=enc.episodes,
        visits=len(counted),
    )
