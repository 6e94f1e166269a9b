"""How far the vehicle has booted: what it can do at each second of vehicle time.

ArduCopter comes up in stages, measured on ArduCopter 4.7 SITL (`-w`, speedups 10 and 20 give
the same vehicle times): the main loop and mission storage are ready at 2.5 s ("ArduPilot
Ready"); the GPS has a fix at 10 s (GLOBAL_POSITION_INT leaves 0,0); the EKF origin and home
are set at 20 s; the pre-arm checks of modes without position pass at 23.5 s; the EKF uses the
GPS at 41.3 s (absolute position: GUIDED, AUTO and LOITER can arm). Before "Ready" arming is
refused as "System not initialised" and a mission upload gets NO_SPACE ("Only 0 items are
supported"): AP_Mission has not sized its storage yet.

The mock keeps that order and those proportions but scales them to `position_s` (the
`prearm_s` of `MockVehicle`), so a test can have a ready vehicle in a fraction of a second.
PX4's flavour has no stages: everything is ready at `position_s`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from uavmon.mission.items import MissionType

if TYPE_CHECKING:
    from sitl_mock.mission_protocol import MissionHost

# EKF_STATUS_REPORT flags (EKF_STATUS_FLAGS) as ArduCopter SITL reports them.
EKF_UNINITIALIZED = 0x400
EKF_ALIGNED = 0xA7  # attitude, velocities, vertical position, constant-position mode
EKF_USING_GPS = 0x33F  # ... and relative, absolute and predicted horizontal position


@dataclass(frozen=True)
class BootTimeline:
    """Vehicle seconds after boot at which each stage is reached."""

    init_s: float  # main loop running, mission storage sized ("ArduPilot Ready")
    gps_fix_s: float  # GPS 3D fix: the position telemetry carries a position
    origin_s: float  # EKF origin and home set (HOME_POSITION)
    sensors_s: float  # pre-arm checks pass in modes that need no position
    position_s: float  # the EKF uses GPS: absolute position, position modes armable


ARDUCOPTER_SITL = BootTimeline(init_s=2.52, gps_fix_s=10.0, origin_s=20.0, sensors_s=23.5,
                               position_s=41.3)


def arducopter_timeline(position_s: float, init_s: float | None = None) -> BootTimeline:
    """The measured stages scaled to `position_s`; "Ready" never later than the firmware's
    2.5 s unless `init_s` says so (a test that wants a long boot window)."""
    m = ARDUCOPTER_SITL
    scale = max(position_s, 0.0) / m.position_s
    init = min(m.init_s, m.init_s * scale) if init_s is None else max(init_s, 0.0)
    later = max(init, position_s)

    def stage(measured: float) -> float:
        return min(max(init, measured * scale), later)

    return BootTimeline(init, stage(m.gps_fix_s), stage(m.origin_s), stage(m.sensors_s), later)


def flat_timeline(position_s: float) -> BootTimeline:
    """PX4's flavour: up at once, healthy at `position_s`."""
    return BootTimeline(0.0, 0.0, 0.0, position_s, position_s)


@dataclass(frozen=True)
class Readiness:
    """Questions about the boot, asked at a vehicle time `t`."""

    timeline: BootTimeline

    def initialised(self, t: float) -> bool:
        return t >= self.timeline.init_s

    def has_gps_fix(self, t: float) -> bool:
        return t >= self.timeline.gps_fix_s

    def home_set(self, t: float) -> bool:
        return t >= self.timeline.origin_s

    def position_ok(self, t: float) -> bool:
        return t >= self.timeline.position_s

    def prearm_ok(self, t: float, needs_position: bool) -> bool:
        """The SYS_STATUS pre-arm bit: ArduCopter checks for the mode it is in."""
        if t < self.timeline.sensors_s:
            return False
        return self.position_ok(t) or not needs_position

    def arm_refusal(self, t: float, needs_position: bool) -> str | None:
        """The firmware's STATUSTEXT for an arm command refused by its pre-arm checks."""
        tl = self.timeline
        if not self.initialised(t):
            return "Arm: System not initialised"
        if t < tl.sensors_s:
            # SITL's IMUs settle in two steps: accelerometers first, then gyros.
            halfway = tl.init_s + 0.55 * (tl.sensors_s - tl.init_s)
            return "Arm: Accels inconsistent" if t < halfway else "Arm: Gyros inconsistent"
        if needs_position and not self.position_ok(t):
            return "Arm: Need Position Estimate"
        return None

    def ekf_flags(self, t: float) -> int:
        if not self.initialised(t):
            return EKF_UNINITIALIZED
        return EKF_USING_GPS if self.position_ok(t) else EKF_ALIGNED

    def stages_between(self, t0: float, t1: float) -> list[str]:
        """Stages reached in (t0, t1], in order: 'init', 'gps', 'origin', 'position'."""
        tl = self.timeline
        named = [("init", tl.init_s), ("gps", tl.gps_fix_s), ("origin", tl.origin_s),
                 ("position", tl.position_s)]
        return [name for name, at in named if t0 < at <= t1]

    def next_stage_after(self, t: float) -> float:
        tl = self.timeline
        later = [s for s in (tl.init_s, tl.gps_fix_s, tl.origin_s, tl.position_s) if s > t]
        return min(later, default=float("inf"))


def mission_storage_limit(host: MissionHost, mission_type: int) -> int:
    """How many items a list can take now: ArduCopter's mission storage holds none until the
    boot is done (AP_Mission sizes it in init), so an early upload gets NO_SPACE."""
    limit = int(host.flavour.item_limits[mission_type])
    readiness = getattr(host, "readiness", None)
    if (readiness is not None and mission_type == MissionType.MISSION
            and not readiness.initialised(host.clock.now())):
        return 0
    return limit
