"""The latest of everything the vehicle reports, kept up to date by the reader thread.

`Telemetry` listens on a `Link` and keeps flavour-neutral state: position, attitude, GPS,
home, flight mode (as a `FlightMode` and the autopilot's own name), armed, readiness hints
(SYS_STATUS pre-arm bit, EKF status), mission progress in *caller* numbering (ArduPilot's
home at seq 0 already taken off), reached items, vehicle time and the STATUSTEXT log.
Readers take consistent snapshots under a lock; `wait_until` blocks on a condition that
every update notifies, with a vehicle-time `Deadline`.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from uavmon.mavlink.deadline import Deadline, wall_now
from uavmon.mavlink.errors import LinkTimeout, VehicleLost
from uavmon.mavlink.flavour import Flavour, FlightMode
from uavmon.mavlink.link import Link
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionType

PREARM_BIT = mavlink.MAV_SYS_STATUS_PREARM_CHECK
EKF_POS_HORIZ_ABS = mavlink.EKF_POS_HORIZ_ABS
STATUSTEXT_KEEP = 500
# A refusal's STATUSTEXT is sent in the same tick as the refusal ("Only 650 items are
# supported", then the NACK); a text that reached us longer before it is not its explanation.
REFUSAL_LEAD_S = 0.5


@dataclass(frozen=True)
class Position:
    """GLOBAL_POSITION_INT in SI units (degrees, metres, m/s)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    rel_alt_m: float
    vn_mps: float
    ve_mps: float
    vd_mps: float
    heading_deg: float | None
    time_boot_ms: int
    vehicle_time_s: float


@dataclass(frozen=True)
class Attitude:
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    time_boot_ms: int


@dataclass(frozen=True)
class HomePosition:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


@dataclass(frozen=True)
class StatusText:
    severity: int
    text: str
    vehicle_time_s: float
    wall_s: float = 0.0  # when it reached us: a refusal's explanation is the text beside it


@dataclass(frozen=True)
class Reached:
    """A MISSION_ITEM_REACHED, in caller numbering, with when it came: our monotonic
    vehicle time and the vehicle's own time_boot_ms at that moment."""

    seq: int
    vehicle_time_s: float
    time_boot_ms: int | None = None


@dataclass
class TelemetryState:
    """Everything known so far; `Telemetry.snapshot()` hands out copies."""

    armed: bool = False
    custom_mode: int | None = None
    base_mode: int = 0
    system_status: int = 0
    mode: FlightMode | None = None
    mode_name: str = ""
    position: Position | None = None
    attitude: Attitude | None = None
    home: HomePosition | None = None
    gps_fix_type: int | None = None
    satellites: int | None = None
    prearm_ok: bool | None = None  # None: the vehicle does not report the pre-arm bit
    ekf_position_ok: bool | None = None  # None: no EKF_STATUS_REPORT
    landed_state: int | None = None  # MAV_LANDED_STATE
    mission_current: int | None = None  # caller numbering; None before start / at home
    mission_total: int | None = None
    mission_state: int | None = None  # MISSION_STATE
    reached: tuple[Reached, ...] = ()  # immutable, so snapshots share it
    battery_pct: int | None = None  # battery 1's remaining charge (BATTERY_STATUS, else SYS_STATUS)
    battery_used_wh: float | None = None  # its energy drawn (BATTERY_STATUS; None: not reported)
    battery_at_s: float | None = None  # our vehicle time when the last of these came
    vehicle_time_s: float = 0.0
    time_boot_ms: int | None = None


class Telemetry:
    """Live vehicle state fed by a `Link`'s reader thread (see the module docstring)."""

    def __init__(self, link: Link, flavour: Flavour) -> None:
        self.link = link
        self.flavour = flavour
        self._offset = flavour.home_offset(MissionType.MISSION)
        self._state = TelemetryState()
        self._cond = threading.Condition()
        self.statustexts: collections.deque[StatusText] = collections.deque(maxlen=STATUSTEXT_KEEP)
        self._statustext_callbacks: list[Callable[[StatusText], None]] = []
        self._reached_callbacks: list[Callable[[Reached], None]] = []
        self._chunks: dict[int, list[str]] = {}
        self.last_message_wall: dict[str, float] = {}
        self._handlers = {
            "HEARTBEAT": self._heartbeat, "GLOBAL_POSITION_INT": self._position,
            "ATTITUDE": self._attitude, "HOME_POSITION": self._home, "GPS_RAW_INT": self._gps,
            "SYS_STATUS": self._sys_status, "EKF_STATUS_REPORT": self._ekf,
            "EXTENDED_SYS_STATE": self._extended, "MISSION_CURRENT": self._mission_current,
            "MISSION_ITEM_REACHED": self._reached, "STATUSTEXT": self._statustext,
            "BATTERY_STATUS": self._battery_status,
        }
        link.add_listener(self._on_message)

    # ---- reading ----------------------------------------------------------------------

    def snapshot(self) -> TelemetryState:
        """A consistent copy of the current state."""
        with self._cond:
            state = TelemetryState(**self._state.__dict__)
        state.vehicle_time_s = self.link.clock.now_s()
        state.time_boot_ms = self.link.clock.time_boot_ms
        return state

    def __getattr__(self, name: str):
        # telemetry.armed, telemetry.position ...: the latest value of one field.
        if name.startswith("_") or name not in TelemetryState.__dataclass_fields__:
            raise AttributeError(name)
        with self._cond:
            return getattr(self._state, name)

    def on_statustext(self, callback: Callable[[StatusText], None]) -> None:
        self._statustext_callbacks.append(callback)

    def on_reached(self, callback: Callable[[Reached], None]) -> None:
        self._reached_callbacks.append(callback)

    def statustexts_since(self, vehicle_time_s: float) -> list[StatusText]:
        with self._cond:
            return [s for s in self.statustexts if s.vehicle_time_s >= vehicle_time_s]

    def reason_since(self, vehicle_time_s: float, wait_s: float = 0.0) -> str | None:
        """What the vehicle said since then, for an error message: its warnings (or, if
        none, anything), deduplicated; waits up to `wait_s` wall seconds if it said nothing
        yet (the STATUSTEXT explaining a refusal may trail the refusal)."""
        return _reason(_awaited(lambda: self.statustexts_since(vehicle_time_s), wait_s))

    def reason_for_refusal(self, wait_s: float) -> str | None:
        """Why the vehicle refused what it just refused: the texts that reached us within
        `REFUSAL_LEAD_S` before the refusal (now) or up to `wait_s` after it. A text from
        earlier in the exchange ("EKF3 IMU0 is using GPS") is no explanation, and citing
        it when the real one was lost would mislead: then no reason is given."""
        since = wall_now() - REFUSAL_LEAD_S

        def beside() -> list[StatusText]:
            with self._cond:
                return [s for s in self.statustexts if s.wall_s >= since]

        return _reason(_awaited(beside, wait_s))

    def wait_until(self, predicate: Callable[[TelemetryState], bool], timeout_s: float,
                   what: str, *, fail_on_loss: bool = True) -> TelemetryState:
        """Block until `predicate(state)` holds; vehicle-time deadline with wall fallback.

        Raises `VehicleLost` if the heartbeat is lost meanwhile (unless `fail_on_loss` is
        False) and `LinkTimeout` naming `what` when the deadline passes.
        """
        deadline = Deadline(timeout_s, self.link.clock)
        while True:
            state = self.snapshot()
            if predicate(state):
                return state
            if fail_on_loss and not self.link.vehicle_connected:
                raise VehicleLost(f"vehicle heartbeat lost while waiting for {what}")
            if deadline.expired():
                raise LinkTimeout(f"timed out after {deadline.describe()} waiting for {what}")
            with self._cond:
                self._cond.wait(timeout=min(0.1, max(0.005, deadline.wall_remaining())))

    # ---- updating (reader thread) -----------------------------------------------------

    def _on_message(self, msg) -> None:
        if not self.link.from_vehicle(msg):
            return
        mtype = msg.get_type()
        handler = self._handlers.get(mtype)
        if handler is None:
            return
        self.last_message_wall[mtype] = wall_now()
        with self._cond:
            handler(msg)
            self._cond.notify_all()

    def _heartbeat(self, msg) -> None:
        s = self._state
        s.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        s.base_mode = msg.base_mode
        s.custom_mode = msg.custom_mode
        s.system_status = msg.system_status
        s.mode = self.flavour.mode_of(msg.custom_mode)
        s.mode_name = self.flavour.mode_name(msg.custom_mode)

    def _position(self, msg) -> None:
        heading = None if msg.hdg == 65535 else msg.hdg / 100.0
        self._state.position = Position(
            msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0, msg.relative_alt / 1000.0,
            msg.vx / 100.0, msg.vy / 100.0, msg.vz / 100.0, heading, int(msg.time_boot_ms),
            self.link.clock.now_s())

    def _attitude(self, msg) -> None:
        self._state.attitude = Attitude(msg.roll, msg.pitch, msg.yaw, int(msg.time_boot_ms))

    def _home(self, msg) -> None:
        self._state.home = HomePosition(msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)

    def _gps(self, msg) -> None:
        self._state.gps_fix_type = msg.fix_type
        self._state.satellites = None if msg.satellites_visible == 255 else msg.satellites_visible

    def _sys_status(self, msg) -> None:
        if msg.onboard_control_sensors_present & PREARM_BIT:
            self._state.prearm_ok = bool(msg.onboard_control_sensors_health & PREARM_BIT)
        self._battery(msg.battery_remaining)

    def _battery_status(self, msg) -> None:
        if msg.id == 0:  # battery 1, the one SYS_STATUS summarises
            if msg.energy_consumed >= 0:  # hectojoules; -1: not measured
                self._state.battery_used_wh = msg.energy_consumed / 36.0
            self._battery(msg.battery_remaining)

    def _battery(self, remaining: int) -> None:
        """-1 is "not known" (no monitor, or not estimated yet)."""
        if 0 <= remaining <= 100:
            self._state.battery_pct = int(remaining)
            self._state.battery_at_s = self.link.clock.now_s()

    def _ekf(self, msg) -> None:
        self._state.ekf_position_ok = bool(msg.flags & EKF_POS_HORIZ_ABS)

    def _extended(self, msg) -> None:
        self._state.landed_state = msg.landed_state

    def _mission_current(self, msg) -> None:
        s = self._state
        seq = msg.seq - self._offset
        s.mission_current = seq if seq >= 0 else None
        s.mission_total = getattr(msg, "total", None)
        if s.mission_total == 65535:  # UINT16_MAX: not supported by this vehicle
            s.mission_total = None
        s.mission_state = getattr(msg, "mission_state", None)

    def _reached(self, msg) -> None:
        seq = msg.seq - self._offset
        if seq < 0:
            return
        reached = self._state.reached
        if reached and reached[-1].seq == seq:
            return  # PX4 repeats MISSION_ITEM_REACHED for a while; a revisit has others between
        entry = Reached(seq, self.link.clock.now_s(), self.link.clock.time_boot_ms)
        self._state.reached = (*reached, entry)
        for callback in self._reached_callbacks:
            callback(entry)

    def _statustext(self, msg) -> None:
        text = msg.text if isinstance(msg.text, str) else msg.text.decode("utf-8", "replace")
        text = text.rstrip("\x00")
        chunk_id = getattr(msg, "id", 0)
        if chunk_id:  # MAVLink 2 long text in 50-character chunks
            parts = self._chunks.setdefault(chunk_id, [])
            parts.append(text)
            if len(text) == 50:
                return
            text = "".join(self._chunks.pop(chunk_id))
        entry = StatusText(msg.severity, text, self.link.clock.now_s(), wall_now())
        self.statustexts.append(entry)
        for callback in self._statustext_callbacks:
            callback(entry)


def _awaited(texts: Callable[[], list[StatusText]], wait_s: float) -> list[StatusText]:
    """`texts()`, asked again for up to `wait_s` wall seconds while it is empty (an explanation
    may trail what it explains)."""
    deadline = Deadline(wait_s)
    found = texts()
    while not found and not deadline.expired():
        time.sleep(0.02)
        found = texts()
    return found


def _reason(texts: list[StatusText]) -> str | None:
    """The vehicle's warnings among `texts` (or, if none, all of them), each once."""
    warnings = [t.text for t in texts if t.severity <= mavlink.MAV_SEVERITY_NOTICE] or \
        [t.text for t in texts]
    return "; ".join(dict.fromkeys(warnings)) or None
