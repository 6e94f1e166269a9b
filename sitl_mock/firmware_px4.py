"""PX4 as the mock plays it: a multicopter with PX4's modes, commander and mission protocol.

Every number is the firmware's default (parameter names in comments), checked against PX4
`mavlink_mission.cpp/h`, `px4_custom_mode.h`, `dataman`, navigator and commander. The methods
act on the vehicle's state as its behaviour mixin does (`sitl_mock.behaviour`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

from sitl_mock import item_rules
from sitl_mock.firmware import (
    BEHAVIOUR_LAND,
    BEHAVIOUR_MISSION,
    BEHAVIOUR_RTL,
    BEHAVIOUR_TAKEOFF,
    CAP_COMMON,
    CAP_PARAM_ENCODE_BYTEWISE,
    ID_ATTITUDE,
    ID_EXTENDED_SYS_STATE,
    ID_GLOBAL_POSITION_INT,
    ID_GPS_RAW_INT,
    ID_HOME_POSITION,
    ID_MISSION_CURRENT,
    ID_SYS_STATUS,
    ID_SYSTEM_TIME,
    ID_VFR_HUD,
    MAV_PARAM_TYPE_INT32,
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_DENIED,
    MAV_RESULT_TEMPORARILY_REJECTED,
    MAV_RESULT_UNSUPPORTED,
    SEV_CRITICAL,
    SEV_WARNING,
    Firmware,
)
from sitl_mock.mission_protocol_px4 import PX4VehicleMissionProtocol
from sitl_mock.mission_runner import MISSION_STATE_COMPLETE, MISSION_STATE_NOT_STARTED
from sitl_mock.params import Param
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

if TYPE_CHECKING:
    from sitl_mock.params import ParamTable
    from sitl_mock.vehicle import MockVehicle

# PX4 custom_mode = (sub_mode << 24) | (main_mode << 16) (px4_custom_mode.h).
PX4_MAIN_MANUAL, PX4_MAIN_ALTCTL, PX4_MAIN_POSCTL, PX4_MAIN_AUTO = 1, 2, 3, 4
PX4_MAIN_STABILIZED = 7
PX4_AUTO_SUB = {"READY": 1, "TAKEOFF": 2, "LOITER": 3, "MISSION": 4, "RTL": 5, "LAND": 6}


def px4_custom_mode(main: int, sub: int = 0) -> int:
    return (sub << 24) | (main << 16)


PX4_MODES: dict[str, int] = {
    "MANUAL": px4_custom_mode(PX4_MAIN_MANUAL),
    "ALTCTL": px4_custom_mode(PX4_MAIN_ALTCTL),
    "POSCTL": px4_custom_mode(PX4_MAIN_POSCTL),
    "STABILIZED": px4_custom_mode(PX4_MAIN_STABILIZED),
    **{f"AUTO.{name}": px4_custom_mode(PX4_MAIN_AUTO, sub) for name, sub in PX4_AUTO_SUB.items()},
}


class PX4Firmware(Firmware):
    """PX4 1.14, a quadcopter."""

    name = "px4"
    autopilot = mavlink.MAV_AUTOPILOT_PX4
    battery_family = "px4"  # BAT1_* parameters, COM_LOW_BAT_ACT
    mission_protocol = PX4VehicleMissionProtocol
    modes = PX4_MODES
    mode_behaviour: ClassVar[dict[str, str]] = {
        "AUTO.MISSION": BEHAVIOUR_MISSION, "AUTO.RTL": BEHAVIOUR_RTL, "AUTO.LAND": BEHAVIOUR_LAND,
        "AUTO.TAKEOFF": BEHAVIOUR_TAKEOFF}
    boot_mode = "AUTO.LOITER"
    mission_mode = "AUTO.MISSION"
    hold_mode = "AUTO.LOITER"
    rtl_mode = "AUTO.RTL"
    land_mode = "AUTO.LAND"
    takeoff_mode = "AUTO.TAKEOFF"
    armable_modes = frozenset({"MANUAL", "ALTCTL", "POSCTL", "STABILIZED", "AUTO.LOITER",
                               "AUTO.MISSION", "AUTO.TAKEOFF", "AUTO.READY"})
    capabilities = CAP_COMMON | CAP_PARAM_ENCODE_BYTEWISE
    firmware_version = (1 << 24) | (14 << 16) | (3 << 8) | 255
    usb_ids = (0x26AC, 0x0011)
    # dataman: CONFIG_NUM_MISSION_ITMES_SUPPORTED, DM_KEY_FENCE_POINTS_MAX, DM_KEY_SAFE_POINTS_MAX
    item_limits: ClassVar[dict[int, int]] = {MissionType.MISSION: 1000, MissionType.FENCE: 64,
                                             MissionType.RALLY: 32}
    supported_frames = frozenset({0, 2, 3, 5, 6})
    home_at_seq0 = False
    partial_writes = False
    legacy_item_requests = False
    rerequest_s = 0.25  # MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
    transfer_timeout_s = 5.0  # MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
    # The "normal" MAVLink mode's default streams (mavlink_main.cpp), Hz.
    streams_at_boot: ClassVar[dict[int, float]] = {
        ID_SYS_STATUS: 1.0, ID_SYSTEM_TIME: 1.0, ID_GPS_RAW_INT: 1.0, ID_ATTITUDE: 15.0,
        ID_GLOBAL_POSITION_INT: 5.0, ID_HOME_POSITION: 0.5, ID_EXTENDED_SYS_STATE: 1.0,
        ID_MISSION_CURRENT: 1.0, ID_VFR_HUD: 4.0}
    reached_repeats = 10  # "send the reached message another 10 times"
    reached_for_final_land = True
    cruise_speed_ms = 5.0  # MPC_XY_CRUISE
    climb_speed_ms = 1.5  # MPC_TKO_SPEED
    descent_speed_ms = 0.7  # MPC_LAND_SPEED
    acceptance_radius_m = 10.0  # NAV_ACC_RAD (overridden by a waypoint's param2)
    item_acceptance_radius_used = True
    rtl_alt_m = 60.0  # RTL_RETURN_ALT
    takeoff_alt_m = 2.5  # MIS_TAKEOFF_ALT
    prearm_s = 5.0
    gcs_failsafe_s = 10.0  # COM_DL_LOSS_T, NAV_DLL_ACT=2 (Return)
    gcs_failsafe_hold_s = 5.0  # COM_FAIL_ACT_T: hold before the failsafe action
    fence_inside_all = False
    int_params_bytewise = True
    resumes_stored_current = True
    arm_refused_text = "Arming denied: Resolve system health failures first"
    arm_refused_result = MAV_RESULT_TEMPORARILY_REJECTED
    mode_refused_result = MAV_RESULT_TEMPORARILY_REJECTED
    unknown_mode_result = MAV_RESULT_UNSUPPORTED
    bad_number_result = MAV_RESULT_DENIED
    arm_text = "Armed by external command"
    disarm_text = "Disarmed by external command"
    auto_disarm_text = "Disarmed by auto preflight disarming"
    disarm_in_air_text = "Disarming denied: not landed"
    disarm_in_air_result = MAV_RESULT_TEMPORARILY_REJECTED
    preflight_disarm_param = "COM_DISARM_PRFLT"
    failsafe_cleared_text = "Data link regained"
    current_out_of_range_text = "WPM: WP CURR CMD: Not in list"
    current_out_of_range_result = MAV_RESULT_DENIED
    current_refused_while_uploading = True
    reposition_refused_result = MAV_RESULT_DENIED
    reposition_enters_hold = True
    arming_starts_mission = True

    def custom_mode_of_command(self, main: int, sub: int) -> int:
        return px4_custom_mode(main, sub)

    def check_item(self, item: MissionItem, mission_type: int, last_seq: int | None,
                   on_board: int) -> int:
        return item_rules.px4_check(item, self, mission_type)

    def default_params(self, sysid: int) -> list[Param]:
        i = MAV_PARAM_TYPE_INT32
        return [
            Param("MAV_SYS_ID", sysid, i),
            Param("MAV_TYPE", self.mav_type, i),
            Param("MPC_XY_CRUISE", self.cruise_speed_ms),
            Param("MPC_TKO_SPEED", self.climb_speed_ms),
            Param("MPC_LAND_SPEED", self.descent_speed_ms),
            Param("NAV_ACC_RAD", self.acceptance_radius_m),
            Param("MIS_TAKEOFF_ALT", self.takeoff_alt_m),
            Param("RTL_RETURN_ALT", self.rtl_alt_m),
            Param("RTL_LAND_DELAY", 0.0),
            Param("NAV_DLL_ACT", 2, i),
            Param("COM_DL_LOSS_T", self.gcs_failsafe_s, i),
            Param("COM_FAIL_ACT_T", self.gcs_failsafe_hold_s),
            Param("COM_DISARM_PRFLT", 10.0),
            Param("COM_DISARM_LAND", 2.0),
            Param("GF_MAX_VER_DIST", 0.0),
        ]

    def rtl_params(self, params: ParamTable) -> tuple[float, float]:
        return params["RTL_RETURN_ALT"], params["RTL_LAND_DELAY"]

    def acceptance_default(self, params: ParamTable) -> float:
        return params["NAV_ACC_RAD"]

    def base_mode_flags(self, guided: bool) -> int:
        if not guided:
            return 0
        return mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED

    # ------------------------------------------------------------------ the mission on board
    def executing_seq(self, v: MockVehicle) -> int | None:
        return v.runner.current  # its current item, flying or not

    def mission_replaced(self, v: MockVehicle, items: list[MissionItem], current: int | None,
                         was_running: bool, now: float) -> None:
        # PX4 restarts the mission at the `current` of the new upload (or 0).
        runner = v.runner
        start = current if current is not None and current < len(items) else 0
        if not items:
            runner.pause(now)
            runner.current = 0
            if was_running:
                v._enter_mode(self.hold_mode, now)
            return
        runner.current = start
        if runner.state == MISSION_STATE_COMPLETE:
            runner.state = MISSION_STATE_NOT_STARTED
        if was_running:
            runner.start(now, start)
        else:
            v._on_current_changed(start)
        v.store.current_seq = runner.current
        v.store.save()  # PX4 keeps its mission state (current item) in dataman too

    def on_reached(self, v: MockVehicle, seq: int, t: float) -> None:
        v.broadcast(mavlink.MAVLink_mission_item_reached_message(seq))
        if self.reached_repeats:
            v._reached_repeats = [[seq, self.reached_repeats]]
            v._next_reached_repeat = v.clock.now() + 1.0

    def on_mission_complete(self, v: MockVehicle, t: float) -> None:
        if v.flight.landed:
            v._start_disarm_timer(v.params["COM_DISARM_LAND"], 0.0)
        else:  # AUTO.LOITER at the last item's position
            v.mode = self.hold_mode
            v.flight.settle(t)

    def on_touchdown(self, v: MockVehicle, t: float) -> None:
        v._start_disarm_timer(v.params["COM_DISARM_LAND"], 0.0)

    # ------------------------------------------------------------------ modes and arming
    def mode_refusals(self, v: MockVehicle, name: str) -> list[tuple[str, int]]:
        """PX4 commander's refusals."""
        behaviour = v._behaviour(name)
        if behaviour == BEHAVIOUR_MISSION and not v.runner.has_mission:
            return [("Mode change to Mission rejected: no valid mission", SEV_WARNING)]
        if behaviour in (BEHAVIOUR_RTL, BEHAVIOUR_LAND, BEHAVIOUR_TAKEOFF) and not v._ekf_ready():
            return [("Mode change failed: need position estimate", SEV_WARNING)]
        return []

    def arm_refusal(self, v: MockVehicle) -> str | None:
        if not v._ekf_ready():
            return self.arm_refused_text
        if v.mode not in self.armable_modes:
            return "Arming denied: not allowed in this mode"
        return None

    def takeoff_command(self, v: MockVehicle, alt: float) -> int:
        """param7 is AMSL; NaN means MIS_TAKEOFF_ALT above home. AUTO.TAKEOFF, then hold."""
        if not v.armed:
            v.statustext("Takeoff denied: disarmed", SEV_WARNING)
            return MAV_RESULT_TEMPORARILY_REJECTED
        now = v.clock.now()
        rel = v.params["MIS_TAKEOFF_ALT"] if not math.isfinite(alt) else alt - v.home[2]
        v.mode = self.takeoff_mode or v.mode
        v.runner.pause(now)
        v._takeoff_then_hold(now, rel)
        return MAV_RESULT_ACCEPTED

    def mission_start(self, v: MockVehicle, first: int, last: int) -> int:
        if not v.runner.has_mission:
            return MAV_RESULT_DENIED
        if first > 0:
            v.runner.current = first
        v._enter_mode(self.mission_mode, v.clock.now())
        return MAV_RESULT_ACCEPTED

    def gcs_failsafe(self, v: MockVehicle, now: float) -> None:
        """Hold COM_FAIL_ACT_T, then return (the vehicle's failsafe check takes it on)."""
        v.statustext("Connection to ground station lost", SEV_CRITICAL)
        v._enter_mode(self.hold_mode, now)
        v._failsafe_action_timer.duration_s = v.params["COM_FAIL_ACT_T"]
        v._failsafe_action_timer.start()
