"""Wait for what a real autopilot needs before a flight, saying what it waits for.

A vehicle that has just booted is not ready to fly, and says so in its own way. ArduCopter
reports GLOBAL_POSITION_INT at 0, 0 until its EKF uses GPS, a few seconds after boot;
its pre-arm checks fail meanwhile (SYS_STATUS health lacks the pre-arm bit, STATUSTEXT
"PreArm: ..."); and right after a boot with wiped storage it refuses the first mission with
MAV_MISSION_NO_SPACE ("Only 0 items are supported"). A ground station that acts on the
first answer flies nowhere: the 0, 0 position lies outside every network.

`Preflight` waits on the vehicle's clock for each of these in turn, prints one line when
it starts waiting and one when the reason changes, and when the wait runs out fails with
what the vehicle last said (its STATUSTEXT), not with a bare timeout.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from typing import TypeVar

from uavmon.errors import OperationFailed
from uavmon.mavlink.deadline import Deadline
from uavmon.mavlink.errors import MissionTransferFailed
from uavmon.mavlink.telemetry import HomePosition, Position, TelemetryState
from uavmon.mavlink.wire import mavlink

POSITION_TIMEOUT_S = 120.0  # vehicle seconds for the EKF to use GPS after boot
STORAGE_TIMEOUT_S = 60.0  # vehicle seconds for mission storage to come up after boot
STORAGE_RETRY_S = 2.0  # vehicle seconds between uploads while storage is not ready
POLL_WALL_S = 0.02
NULL_ISLAND_DEG = 0.001  # about 110 m
_NO_STORAGE = re.compile(r"\bonly 0 items are supported", re.IGNORECASE)

T = TypeVar("T")


def position_not_usable(s: TelemetryState) -> str | None:
    """Why the reported position cannot be flown from yet (None: it can)."""
    if s.position is None:
        return "no position report yet"
    reasons = []
    if s.gps_fix_type is not None and s.gps_fix_type < 3:
        reasons.append(f"GPS fix type {s.gps_fix_type}, needs a 3D fix")
    if s.ekf_position_ok is False:
        reasons.append("EKF has no absolute position")
    if _is_null_island(s.position):
        reasons.append(f"position reported at {s.position.lat_deg:.6f}, {s.position.lon_deg:.6f}, "
                       "by 0, 0: no EKF origin yet")
    elif s.home is not None and _is_null_island(s.home):
        reasons.append("home reported by 0, 0: no EKF origin yet")
    return "; ".join(reasons) or None


def _is_null_island(p: Position | HomePosition) -> bool:
    """At or next to 0, 0: ArduPlane SITL has reported tens of metres off it, with a 3D fix,
    before its EKF origin was set (a real network there is in the Gulf of Guinea)."""
    return abs(p.lat_deg) < NULL_ISLAND_DEG and abs(p.lon_deg) < NULL_ISLAND_DEG


def storage_not_ready(failure: MissionTransferFailed) -> bool:
    """True for ArduPilot's refusal of a mission while its storage is not up yet (a mission
    too big for a working store is refused the same way, but names a capacity above 0)."""
    return failure.result == "MAV_MISSION_NO_SPACE" and bool(_NO_STORAGE.search(str(failure)))


class Preflight:
    """The waits before a takeoff on one vehicle; `say` prints one line for a person."""

    def __init__(self, vehicle, say: Callable[[str], None] | None = None,
                 idle: Callable[[float], None] | None = None) -> None:
        """`idle(wall_s)` sleeps between looks and raises to end the wait (the flight loop
        stops there when asked to, or when the vehicle is lost)."""
        self.vehicle = vehicle
        self.say = say or (lambda line: None)
        self.idle = idle or time.sleep

    def wait_position(self, timeout_s: float = POSITION_TIMEOUT_S) -> HomePosition | Position:
        """Until the vehicle reports a position it can navigate by; returns home if known
        (where it takes off), else that position."""
        telemetry = self.vehicle.telemetry
        deadline = Deadline(timeout_s, self.vehicle.link.clock)
        since = self.vehicle.vehicle_time_s
        said = None
        while True:
            state = telemetry.snapshot()
            reason = position_not_usable(state)
            if reason is None:
                if said is not None:
                    self.say("the vehicle has a position")
                return state.home or state.position
            if reason != said:
                self.say(f"waiting for the vehicle's position ({reason})")
                said = reason
            if deadline.expired():
                raise OperationFailed(self._gave_up(f"a usable position ({reason})", deadline, since))
            self._pause()

    def upload_when_storage_ready(self, upload: Callable[[], T],
                                  timeout_s: float = STORAGE_TIMEOUT_S) -> T:
        """Run `upload`; while the vehicle refuses it for want of mission storage, wait and
        try again (ArduPilot right after a boot with wiped storage)."""
        deadline = Deadline(timeout_s, self.vehicle.link.clock)
        waiting = False
        while True:
            try:
                result = upload()
            except MissionTransferFailed as failure:
                if not storage_not_ready(failure) or deadline.expired():
                    raise
                if not waiting:
                    self.say(f"waiting for the vehicle's mission storage ({_vehicle_words(failure)})")
                    waiting = True
                self._sleep_vehicle(STORAGE_RETRY_S, deadline)
                continue
            if waiting:
                self.say("the vehicle's mission storage is ready")
            return result

    def _gave_up(self, what: str, deadline: Deadline, since_s: float) -> str:
        texts = [t.text for t in self.vehicle.telemetry.statustexts_since(since_s)
                 if t.severity <= mavlink.MAV_SEVERITY_WARNING]
        said = f"; the vehicle last said: {texts[-1]}" if texts else "; the vehicle said nothing"
        return f"the vehicle did not have {what} within {deadline.describe()}{said}"

    def _sleep_vehicle(self, vehicle_s: float, deadline: Deadline) -> None:
        until = Deadline(vehicle_s, self.vehicle.link.clock)
        while not until.expired() and not deadline.expired():
            self._pause()

    def _pause(self) -> None:
        self.idle(POLL_WALL_S)


def _vehicle_words(failure: MissionTransferFailed) -> str:
    text = str(failure)
    marker = "the vehicle said: "
    if marker in text:
        return text.split(marker, 1)[1].split(")", 1)[0]
    return text
