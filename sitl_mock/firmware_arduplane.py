"""ArduPlane as the mock plays it: a fixed wing with ArduPilot's mission protocol.

What differs from ArduCopter, checked against ArduPlane 4.7 (`ArduPlane/config.h`,
`Parameters.cpp`, `commands_logic.cpp`, `mode*.cpp`): plane mode numbers (MANUAL 0 at boot,
AUTO 10, RTL 11, LOITER 12, TAKEOFF 13, GUIDED 15; pymavlink's `mode_mapping_apm`); arming in
any mode; no LAND mode and no takeoff command (a plane takes off from a mission's NAV_TAKEOFF
or in TAKEOFF mode, and lands by a mission's NAV_LAND); waypoints stored with their acceptance
radius and without a hold (`uavmon.mavlink.storage`); loiters flown as circles; a finished
mission switches to RTL ("Mission complete, changing mode to RTL"), and RTL circles over home;
after touchdown it disarms LAND_DISARMDELAY seconds later; the GCS failsafe is off by default
(FS_GCS_ENABL 0). The airframe is `sitl_mock.fixed_wing.FixedWingFlight`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

from sitl_mock.firmware import (
    BEHAVIOUR_MISSION,
    BEHAVIOUR_RTL,
    BEHAVIOUR_TAKEOFF,
    MAV_PARAM_TYPE_INT32,
    MAV_RESULT_FAILED,
    SEV_WARNING,
)
from sitl_mock.firmware_ardupilot import ArduPilotFirmware
from sitl_mock.fixed_wing import FixedWingFlight, Wing
from sitl_mock.flight import Flight, Performance
from sitl_mock.params import Param
from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.items import MissionType

if TYPE_CHECKING:
    from sitl_mock.params import ParamTable
    from sitl_mock.vehicle import MockVehicle

PLANE_MODE_NAMES = ("MANUAL", "CIRCLE", "STABILIZE", "TRAINING", "ACRO", "FBWA", "FBWB", "CRUISE",
                    "AUTOTUNE", "AUTO", "RTL", "LOITER", "TAKEOFF", "GUIDED")
PLANE_MODES: dict[str, int] = {name: number for number, name in mavutil.mode_mapping_apm.items()
                               if name in PLANE_MODE_NAMES}


class ArduPlaneFirmware(ArduPilotFirmware):
    """ArduPlane 4.7, a conventional fixed wing (no VTOL motors)."""

    name = "arduplane"
    mav_type = mavlink.MAV_TYPE_FIXED_WING
    modes = PLANE_MODES
    mode_behaviour: ClassVar[dict[str, str]] = {"AUTO": BEHAVIOUR_MISSION, "RTL": BEHAVIOUR_RTL,
                                                "TAKEOFF": BEHAVIOUR_TAKEOFF}
    boot_mode = "MANUAL"  # INITIAL_MODE
    mission_mode = "AUTO"
    hold_mode = "LOITER"
    rtl_mode = "RTL"
    land_mode = None  # only a mission's NAV_LAND lands a plane (QLAND is a quadplane's)
    takeoff_mode = "TAKEOFF"
    armable_modes = frozenset(PLANE_MODES)  # Mode::_pre_arm_checks: any fixed-wing mode
    position_modes = frozenset({"AUTO", "GUIDED", "LOITER", "RTL", "TAKEOFF", "CIRCLE"})
    auto_navigation_modes = position_modes  # Mode::does_auto_navigation
    item_limits: ClassVar[dict[int, int]] = {MissionType.MISSION: 650, MissionType.FENCE: 84,
                                             MissionType.RALLY: 10}
    reached_for_do_items = True  # Plane::verify_command_callback reports every verified command
    item_acceptance_radius_used = True  # a waypoint's param2 is kept and used (WP_RADIUS if 0)
    cruise_speed_ms = 12.0  # AIRSPEED_CRUISE
    climb_speed_ms = 5.0  # TECS_CLMB_MAX
    descent_speed_ms = 5.0  # TECS_SINK_MAX
    acceptance_radius_m = 90.0  # WP_RADIUS
    rtl_alt_m = 100.0  # RTL_ALTITUDE
    takeoff_alt_m = 0.0  # NAV_TAKEOFF's own altitude
    prearm_s = 10.0
    gcs_failsafe_s = 5.0  # FS_LONG_TIMEOUT
    arm_text = "Throttle armed"  # AP_Arming_Plane::arm
    disarm_text = "Throttle disarmed"
    auto_disarm_text = "Throttle disarmed"
    disarm_in_air_text = ""  # AP_Arming_Plane::disarm refuses while flying, without a word
    preflight_disarm_param = None  # a plane stays armed on the ground until it flies
    mission_waits_in_auto = False  # armed in AUTO, the mission flies (the takeoff throttles up)
    arming_starts_mission = True
    disarm_resets_mission = False  # AP_Arming_Plane::disarm resets it only outside AUTO
    land_completes_mission = False  # Plane::verify_command: a NAV_LAND never completes
    wing: ClassVar[Wing] = Wing()  # WP_LOITER_RAD, RTL_RADIUS, AIRSPEED_MIN/MAX, ROLL_LIMIT_DEG

    def make_flight(self, home_amsl_m: float = 0.0) -> Flight:
        wing = Wing(**{**vars(self.wing), "home_amsl_m": home_amsl_m})
        return FixedWingFlight(Performance(self.cruise_speed_ms, self.climb_speed_ms, self.descent_speed_ms),
                               wing)

    def airframe_params(self) -> list[Param]:
        w = self.wing
        integers = {"AIRSPEED_MIN": w.min_speed_ms, "AIRSPEED_MAX": w.max_speed_ms,
                    "WP_RADIUS": self.acceptance_radius_m, "WP_LOITER_RAD": w.loiter_radius_m,
                    "RTL_RADIUS": w.rtl_radius_m, "RTL_AUTOLAND": 0, "LAND_DISARMDELAY": 20,
                    "FS_GCS_ENABL": 0, "ARMING_CHECK": 1, "FENCE_ENABLE": 0}
        reals = {"AIRSPEED_CRUISE": self.cruise_speed_ms, "TECS_CLMB_MAX": self.climb_speed_ms,
                 "TECS_SINK_MAX": self.descent_speed_ms, "ROLL_LIMIT_DEG": w.roll_limit_deg,
                 "NAVL1_PERIOD": w.l1_period_s,
                 "RTL_ALTITUDE": self.rtl_alt_m, "TKOFF_ALT": 50.0, "FS_LONG_TIMEOUT": self.gcs_failsafe_s}
        return ([Param(name, value) for name, value in reals.items()]
                + [Param(name, value, MAV_PARAM_TYPE_INT32) for name, value in integers.items()])

    def rtl_params(self, params: ParamTable) -> tuple[float, float]:
        return params["RTL_ALTITUDE"], 0.0

    def acceptance_default(self, params: ParamTable) -> float:
        return params["WP_RADIUS"]

    def gcs_failsafe_enabled(self, params: ParamTable) -> bool:
        return params["FS_GCS_ENABL"] != 0

    def reached_text(self, v: MockVehicle, seq: int) -> str | None:
        e, n, _ = v.flight.position(v.clock.now())
        we, wn, _ = v._item_enu(v.runner.items[seq])
        return f"Reached waypoint #{seq} dist {round(math.hypot(e - we, n - wn))}m"

    def mode_refusals(self, v: MockVehicle, name: str) -> list[tuple[str, int]]:
        """Plane::set_mode: armed, a mode that needs a position needs one (nothing else)."""
        if v.armed and name in self.position_modes and not v._ekf_ready():
            return [(f"Mode change to {name} failed: requires position", SEV_WARNING)]
        return []

    def airframe_prearm_failure(self, v: MockVehicle) -> str | None:
        """AP_Arming_Plane::pre_arm_checks: a plane whose mission is still in its landing
        sequence (a LAND is never verified, so it stays there after touchdown) arms only if
        the mission resumes with a takeoff."""
        runner = v.runner
        if runner.in_landing_sequence and not runner.resumes_with_takeoff():
            return "Arm: In landing sequence"
        return None

    def mode_entered(self, v: MockVehicle, name: str, now: float) -> None:
        """Mode::enter: disarmed on the ground in a mode that does not navigate by itself,
        a mission left in its landing sequence starts again from the top."""
        if (v.runner.in_landing_sequence and not v.armed and v.flight.landed
                and name not in self.auto_navigation_modes):
            v.statustext("In landing sequence: mission reset")
            v.runner.reset()

    def takeoff_command(self, v: MockVehicle, alt: float) -> int:
        """handle_command_MAV_CMD_NAV_TAKEOFF: a quadplane's only."""
        return MAV_RESULT_FAILED

    def on_mission_complete(self, v: MockVehicle, t: float) -> None:
        """Plane::exit_mission_callback: AUTO ends in RTL; on the ground it waits to disarm."""
        if v.flight.landed:
            return
        v._enter_mode(self.rtl_mode, t)
        v.statustext("Mission complete, changing mode to RTL")

    def on_touchdown(self, v: MockVehicle, t: float) -> None:
        """The landing's end: disarm LAND_DISARMDELAY later (a return ends in the air)."""
        if v.flight.landed:
            v._start_disarm_timer(v.params["LAND_DISARMDELAY"], 0.0)

    def apply_param(self, flight: Flight, name: str, value: float) -> None:
        """What a PARAM_SET changes in the airframe."""
        if not isinstance(flight, FixedWingFlight):
            return
        fields = {"WP_LOITER_RAD": "loiter_radius_m", "RTL_RADIUS": "rtl_radius_m",
                  "AIRSPEED_MIN": "min_speed_ms", "AIRSPEED_MAX": "max_speed_ms",
                  "ROLL_LIMIT_DEG": "roll_limit_deg", "NAVL1_PERIOD": "l1_period_s"}
        if name in fields:
            setattr(flight.wing, fields[name], float(value))
            if name == "WP_LOITER_RAD":
                flight.loiter_radius_changed()
        elif name == "AIRSPEED_CRUISE":
            flight.perf.cruise = float(value)
        elif name == "TECS_CLMB_MAX":
            flight.perf.climb = max(float(value), 0.1)
        elif name == "TECS_SINK_MAX":
            flight.perf.descent = max(float(value), 0.1)
