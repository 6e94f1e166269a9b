"""ArduPilot as the mock plays it: what ArduCopter and ArduPlane share, and ArduCopter.

Every number is the firmware's default (parameter names in comments), checked against
ArduPilot `GCS_MAVLink/MissionItemProtocol*.cpp`, `AP_Mission`, `AP_Arming`, ArduCopter
`mode.h`/`mode_auto.cpp`, and measured on ArduCopter SITL (tests/fixtures/sitl/). The methods
act on the vehicle's state as its behaviour mixin does (`sitl_mock.behaviour`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from sitl_mock import item_rules
from sitl_mock.firmware import (
    BEHAVIOUR_LAND,
    BEHAVIOUR_MISSION,
    BEHAVIOUR_RTL,
    CAP_COMMON,
    CAP_PARAM_ENCODE_C_CAST,
    MAV_PARAM_TYPE_INT32,
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_DENIED,
    MAV_RESULT_FAILED,
    MAV_STATE_ACTIVE,
    MAV_STATE_BOOT,
    MAV_STATE_CRITICAL,
    MAV_STATE_STANDBY,
    SEV_CRITICAL,
    SEV_WARNING,
    Firmware,
)
from sitl_mock.mission_protocol_ardupilot import ArduPilotVehicleMissionProtocol
from sitl_mock.mission_runner import CMD_WAYPOINT, LAND_COMMANDS
from sitl_mock.params import Param
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

if TYPE_CHECKING:
    from sitl_mock.params import ParamTable
    from sitl_mock.readiness import Readiness
    from sitl_mock.vehicle import MockVehicle

# ArduCopter flight modes (custom_mode numbers, ArduCopter/mode.h).
COPTER_MODES: dict[str, int] = {
    "STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
    "LAND": 9, "POSHOLD": 16, "BRAKE": 17,
}

# AP_Mission::Mission_Command::type(): the names in "Mission: 3 WP".
COMMAND_NAMES = {16: "WP", 17: "LoitUnlim", 18: "LoitTurns", 19: "LoitTime", 20: "RTL", 21: "Land",
                 22: "Takeoff", 30: "ContinueAndChangeAlt", 31: "LoitAltitude", 82: "SplineWP",
                 84: "VTOLTakeoff", 85: "VTOLLand", 93: "Delay", 112: "CondDelay", 114: "CondDist",
                 115: "CondYaw", 178: "ChangeSpeed", 179: "SetHome", 181: "SetRelay", 183: "SetServo",
                 189: "LandStart", 197: "SetROINone", 201: "SetROI", 205: "MountControl",
                 206: "SetCamTrigDst", 207: "FenceEnable", 211: "Gripper"}


class ArduPilotFirmware(Firmware):
    """What every ArduPilot vehicle answers alike: the mission protocol, arming and its texts."""

    autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    battery_family = "ardupilot"  # BATT_* parameters, AP_BattMonitor failsafes
    mission_protocol = ArduPilotVehicleMissionProtocol
    capabilities = CAP_COMMON | CAP_PARAM_ENCODE_C_CAST
    firmware_version = (4 << 24) | (5 << 16) | (7 << 8) | 255
    usb_ids = (0x1209, 0x5741)
    home_at_seq0 = True
    partial_writes = True
    legacy_item_requests = True
    rerequest_s = 1.0  # MissionItemProtocol::update: 1000 ms + stream slowdown
    transfer_timeout_s = 8.0  # upload_timeout_ms
    reached_for_final_land = True  # verify_RTL: reached on touchdown, then disarm (not a LAND)
    zero_alt_keeps_altitude = True
    supported_frames = frozenset({0, 2, 3, 5, 6, 10, 11})
    staged_boot = True
    fence_inside_all = True
    arm_refused_text = "Arm: Need Position Estimate"  # one of several (readiness.arm_refusal)
    arm_refused_result = MAV_RESULT_FAILED
    mode_refused_result = MAV_RESULT_FAILED
    unknown_mode_result = MAV_RESULT_FAILED
    bad_number_result = MAV_RESULT_FAILED
    arm_text = "Arming motors"
    disarm_text = "Disarming motors"
    auto_disarm_text = "Disarming motors"
    disarm_in_air_text = "Disarm: vehicle in air"
    disarm_in_air_result = MAV_RESULT_FAILED
    preflight_disarm_param = "DISARM_DELAY"
    failsafe_cleared_text = "GCS Failsafe Cleared"
    current_out_of_range_text = "Mission item out of range"
    current_out_of_range_result = MAV_RESULT_FAILED
    reposition_refused_result = MAV_RESULT_FAILED
    reposition_mode = "GUIDED"
    follows_position_targets = True
    heartbeat_on_change = True
    same_mode_is_noop = True  # Copter::set_mode: already there, nothing re-run
    mission_waits_in_auto = True
    resets_home_on_arm = True
    disarm_resets_mission = True
    reports_disarm_at_once = True

    def check_item(self, item: MissionItem, mission_type: int, last_seq: int | None,
                   on_board: int) -> int:
        return item_rules.ardupilot_check(item, self, mission_type, last_seq, on_board)

    def default_params(self, sysid: int) -> list[Param]:
        i = MAV_PARAM_TYPE_INT32
        return [Param("SYSID_THISMAV", sysid, i), Param("SYSID_MYGCS", 255, i), *self.airframe_params(),
                Param("MIS_TOTAL", 0, i), Param("MIS_RESTART", 0, i)]

    def airframe_params(self) -> list[Param]:
        """The vehicle's own parameters, between the system ids and the mission's."""
        raise NotImplementedError

    # ------------------------------------------------------------------ telemetry
    def gps_report(self, ready: Readiness, now: float) -> dict[str, object]:
        # SITL's GPS: no fix and no satellites, then fix type 6 with 10.
        fixed = ready.has_gps_fix(now)
        return {"gps_fix": 6 if fixed else 0, "gps_sats": 10 if fixed else 0,
                "position_known": fixed, "home_known": ready.home_set(now),
                "ekf_flags": ready.ekf_flags(now), "mission_mode_off": 0}

    def base_mode_flags(self, guided: bool) -> int:
        flags = mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        return flags | (mavlink.MAV_MODE_FLAG_GUIDED_ENABLED if guided else 0)

    def system_status(self, v: MockVehicle, now: float) -> int:
        """GCS_MAVLINK_Copter::vehicle_system_status."""
        if not v.readiness.initialised(now):
            return MAV_STATE_BOOT
        if v.in_failsafe:
            return MAV_STATE_CRITICAL
        return MAV_STATE_STANDBY if v.flight.landed else MAV_STATE_ACTIVE

    # ------------------------------------------------------------------ the mission on board
    def executing_seq(self, v: MockVehicle) -> int | None:
        return v.runner.executing  # the nav command it holds a copy of

    def mission_replaced(self, v: MockVehicle, items: list[MissionItem], current: int | None,
                         was_running: bool, now: float) -> None:
        # ArduPilot flies the nav command it holds to completion, then reads the new list.
        runner = v.runner
        if not was_running and runner.current >= len(items):
            runner.current = runner.first_seq
        v.store.current_seq = runner.current

    def on_reached(self, v: MockVehicle, seq: int, t: float) -> None:
        """ArduPilot keeps one pending MISSION_ITEM_REACHED per link and sends the latest: of
        the items done in one instant (a takeoff already at height and the DO item after it)
        only the last is reported."""
        pending = v._reached_pending
        if pending is not None and abs(pending[1] - t) > 1e-9:
            v._flush_reached()
        v._reached_pending = (seq, t)
        items = v.runner.items
        if seq < len(items) and items[seq].command == CMD_WAYPOINT:
            v.statustext(self.reached_text(v, seq))

    def reached_text(self, v: MockVehicle, seq: int) -> str:
        """The STATUSTEXT for a waypoint reached."""
        return f"Reached command #{seq}"

    def on_item_started(self, v: MockVehicle, seq: int, item: MissionItem) -> None:
        if item.command != mavlink.MAV_CMD_DO_JUMP:
            v.statustext(f"Mission: {seq} {COMMAND_NAMES.get(item.command, str(item.command))}")

    def on_mission_complete(self, v: MockVehicle, t: float) -> None:
        # ModeAuto::exit_mission: on the ground disarm, in the air loiter in AUTO (no text).
        if v.flight.landed:
            v._disarm_now(self.disarm_text)
        else:
            v.flight.stop(t, "hold")

    def on_touchdown(self, v: MockVehicle, t: float) -> None:
        runner = v.runner
        executing = runner.executing
        landing = executing is not None and runner.items[executing].command in LAND_COMMANDS
        if runner.running and not landing:
            return  # an RTL item: verified, the mission completes, then exit_mission disarms
        v._disarm_now(self.disarm_text, report=executing is None)  # the land detector
        if executing is not None:  # the disarm reset the mission, still running in AUTO:
            runner.begin(t)  # it holds item 1 again (SITL)
            v._heartbeat_now()

    # ------------------------------------------------------------------ modes and arming
    def mode_refusals(self, v: MockVehicle, name: str) -> list[tuple[str, int]]:
        """Copter::set_mode: disarmed, every mode is accepted (the arming checks guard later);
        armed, a mode that needs a position needs one, and AUTO needs a mission that, on the
        ground, starts with a takeoff. Measured on SITL: ACK FAILED and these texts."""
        if not v.armed:
            return []
        if name in self.position_modes and not v._ekf_ready():
            return [(f"Mode change to {name} failed: requires position", SEV_WARNING)]
        if v._behaviour(name) == BEHAVIOUR_MISSION:
            failed = (f"Mode change to {name} failed: init failed", SEV_WARNING)
            if not v.runner.has_mission:
                return [failed]
            if v.flight.landed and not v.runner.starts_with_takeoff():
                return [("Auto: Missing Takeoff Cmd", SEV_CRITICAL), failed]
        return []

    def arm_refusal(self, v: MockVehicle) -> str | None:
        """AP_Arming: pre-arm checks first, then whether the mode allows arming."""
        why = v._ardupilot_prearm_failure(v.clock.now())
        if why is None and v.mode not in self.armable_modes:
            why = f"Arm: {v.mode} mode not armable"
        return why

    def mission_start(self, v: MockVehicle, first: int, last: int) -> int:
        """handle_MAV_CMD_MISSION_START: AUTO (its refusals), auto-armed, the mission running."""
        now = v.clock.now()
        if first != 0 or last != 0:
            return MAV_RESULT_DENIED  # first/last item are not supported
        if v._behaviour() != BEHAVIOUR_MISSION:
            refusals = self.mode_refusals(v, self.mission_mode)
            for text, severity in refusals:
                v.statustext(text, severity)
            if refusals:
                return MAV_RESULT_FAILED
            v._enter_mode(self.mission_mode, now)
        if not v.runner.has_mission:
            return MAV_RESULT_ACCEPTED  # AUTO with nothing to fly
        if v.armed:
            v.auto_armed = True
            if not v.runner.running:
                v.runner.start(now)
        else:
            v.runner.begin(now)
        return MAV_RESULT_ACCEPTED

    def gcs_failsafe(self, v: MockVehicle, now: float) -> None:
        v.statustext("GCS Failsafe", SEV_CRITICAL)
        v._enter_mode(self.rtl_mode, now)


class ArduCopterFirmware(ArduPilotFirmware):
    """ArduCopter 4.x, a quadcopter."""

    name = "ardupilot"
    modes = COPTER_MODES
    mode_behaviour: ClassVar[dict[str, str]] = {"AUTO": BEHAVIOUR_MISSION, "RTL": BEHAVIOUR_RTL,
                                                "LAND": BEHAVIOUR_LAND}
    boot_mode = "STABILIZE"
    mission_mode = "AUTO"
    hold_mode = "LOITER"
    rtl_mode = "RTL"
    land_mode = "LAND"
    takeoff_mode = None
    # ArduCopter arms in manual and GUIDED modes but not AUTO/RTL/LAND ("Mode not armable").
    armable_modes = frozenset({"STABILIZE", "ALT_HOLD", "GUIDED", "LOITER", "POSHOLD"})
    # Mode::requires_GPS() in ArduCopter/mode.h
    position_modes = frozenset({"AUTO", "GUIDED", "LOITER", "RTL", "POSHOLD", "BRAKE"})
    # AP_Mission on SITL storage: 650 items incl. home; fence and rally stores are small.
    item_limits: ClassVar[dict[int, int]] = {MissionType.MISSION: 650, MissionType.FENCE: 84,
                                             MissionType.RALLY: 10}
    reached_for_do_items = True
    land_disarms_first = True
    restarts_nav_on_change = True
    cruise_speed_ms = 5.0  # WPNAV_SPEED 500 cm/s
    climb_speed_ms = 2.5  # WPNAV_SPEED_UP 250 cm/s
    descent_speed_ms = 0.5  # LAND_SPEED 50 cm/s
    acceptance_radius_m = 2.0  # WPNAV_RADIUS 200 cm
    item_acceptance_radius_used = False
    rtl_alt_m = 15.0  # RTL_ALT 1500 cm
    takeoff_alt_m = 2.5
    prearm_s = 10.0  # the EKF position; SITL takes 41.3 s (sitl_mock.readiness scales its stages)
    gcs_failsafe_s = 5.0  # FS_GCS_TIMEOUT 5 s, FS_GCS_ENABLE=1 (RTL)

    def airframe_params(self) -> list[Param]:
        i = MAV_PARAM_TYPE_INT32
        return [
            Param("FRAME_CLASS", 1, i),
            Param("WPNAV_SPEED", self.cruise_speed_ms * 100),
            Param("WPNAV_SPEED_UP", self.climb_speed_ms * 100),
            Param("WPNAV_SPEED_DN", 150.0),
            Param("WPNAV_RADIUS", self.acceptance_radius_m * 100),
            Param("LAND_SPEED", self.descent_speed_ms * 100, i),
            Param("RTL_ALT", self.rtl_alt_m * 100, i),
            Param("RTL_LOIT_TIME", 5000, i),
            Param("FS_GCS_ENABLE", 1, i),
            Param("FS_GCS_TIMEOUT", self.gcs_failsafe_s),
            Param("DISARM_DELAY", 10, i),
            Param("ARMING_CHECK", 1, i),
            Param("FENCE_ENABLE", 0, i),
            Param("FENCE_ALT_MAX", 100.0),
        ]

    def rtl_params(self, params: ParamTable) -> tuple[float, float]:
        return params["RTL_ALT"] / 100.0, params["RTL_LOIT_TIME"] / 1000.0

    def acceptance_default(self, params: ParamTable) -> float:
        return params["WPNAV_RADIUS"] / 100.0

    def takeoff_command(self, v: MockVehicle, alt: float) -> int:
        """Mode::do_user_takeoff: GUIDED, armed, on the ground; refused without a text."""
        if not v.armed or v.mode != "GUIDED" or not v.flight.landed:
            return MAV_RESULT_FAILED
        v.auto_armed = True
        v.flight.takeoff(v.clock.now(), max(alt, 1.0), lambda t: v.flight.settle(t))
        return MAV_RESULT_ACCEPTED
