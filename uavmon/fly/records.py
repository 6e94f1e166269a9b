"""What a flight reports: `FlightProgress` while it flies, `FlightRecord` when it ends.

Plain records, apart from the loop that fills them, so the result writer and the progress
view read them without importing the loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uavmon.fly.handover import EventId
from uavmon.fly.schedule import FlightTiming
from uavmon.planners.base import Visit
from uavmon.sim.metrics import EnduranceStats


@dataclass
class FlightProgress:
    flight_s: float
    horizon_s: float
    visits: int
    events: int
    voi: float
    idle_s: float
    decisions: int
    flights: int = 1
    ground_s: float = 0.0


@dataclass
class FlightRecord:
    """What one flight did, complete or not."""

    planner: str
    visits: list[Visit] = field(default_factory=list)
    decisions: int = 0
    idle_s: list[float] = field(default_factory=list)  # one per waypoint written after a visit
    short_visits: int = 0
    late_arrivals: int = 0
    restarts: int = 0
    send_ons: int = 0  # restarted holds that would have ended late, ended by a jump to the next waypoint
    offers: int = 0
    timing: FlightTiming | None = None
    flight_s: float = 0.0  # how far the flight got on its own clock
    complete: bool = False
    ended_by: str = ""  # "", "interrupted", "vehicle lost"
    wall_s: float = 0.0
    writes: int = 0
    resends: int = 0
    readback: dict | None = None  # the mission read back at the end against what was written
    event_ids: list[EventId] = field(default_factory=list)  # every event counted, once each
    handed_over: set[EventId] | None = None  # what the heads say the UAV acknowledged
    repeated: int = 0  # events offered again after they were counted (not counted again)
    recoveries: list[dict] = field(default_factory=list)  # link trouble survived (`recovery`)
    reseats: int = 0  # times the vehicle was put back on track after it
    endurance: EnduranceStats | None = None  # on a battery: flights, time on the ground, energy
    swaps: list[dict] = field(default_factory=list)  # each landing for a fresh battery, as flown
    returns_on_report: dict = field(default_factory=dict)  # returns its battery report called early
    lowest_battery_pct: int | None = None  # the lowest the vehicle reported
    loiter_circle: list[dict] = field(default_factory=list)  # a fixed wing's circle, measured and trimmed
    epoch_boot_ms: int | None = None  # the vehicle's time_boot_ms at the flight's t = 0
    path_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_x_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path_y_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
