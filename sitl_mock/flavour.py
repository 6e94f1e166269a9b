"""What differs between an ArduCopter and a PX4 multicopter, as a ground station can see it.

Every number here is the firmware's default (parameter names in comments), checked against
ArduPilot `GCS_MAVLink/MissionItemProtocol*.cpp`, `AP_Mission`, ArduCopter `mode.h`, and PX4
`mavlink_mission.cpp/h`, `px4_custom_mode.h`, `dataman`, navigator and commander.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from uavmon.mission.items import MissionType

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12

# MAV_PROTOCOL_CAPABILITY bits this mock really implements.
CAP_MISSION_FLOAT = 1
CAP_PARAM_FLOAT = 2
CAP_MISSION_INT = 4
CAP_COMMAND_INT = 8
CAP_PARAM_ENCODE_BYTEWISE = 16
CAP_MAVLINK2 = 8192
CAP_MISSION_FENCE = 16384
CAP_MISSION_RALLY = 32768
CAP_PARAM_ENCODE_C_CAST = 131072

# ArduCopter flight modes (custom_mode numbers, ArduCopter/mode.h).
COPTER_MODES: dict[str, int] = {
    "STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
    "LAND": 9, "POSHOLD": 16, "BRAKE": 17,
}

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

# What each mode makes the vehicle do (the mock has no pilot sticks: manual modes hold).
BEHAVIOUR_HOLD, BEHAVIOUR_MISSION, BEHAVIOUR_RTL, BEHAVIOUR_LAND, BEHAVIOUR_TAKEOFF = (
    "hold", "mission", "rtl", "land", "takeoff")


@dataclass(frozen=True)
class Flavour:
    """The constants of one autopilot family."""

    name: str
    autopilot: int
    modes: dict[str, int]
    mode_behaviour: dict[str, str]
    boot_mode: str
    mission_mode: str  # the mode that flies the uploaded mission
    hold_mode: str  # where a finished mission or a failsafe hold leaves the vehicle
    rtl_mode: str
    land_mode: str
    takeoff_mode: str | None  # PX4 has AUTO.TAKEOFF; ArduCopter takes off in GUIDED
    armable_modes: frozenset[str]
    capabilities: int
    item_limits: dict[int, int]
    home_at_seq0: bool
    partial_writes: bool
    legacy_item_requests: bool  # ArduPilot asks for items with MISSION_REQUEST
    rerequest_s: float
    transfer_timeout_s: float
    streams_at_boot: dict[int, float]  # message id -> Hz before any GCS asks
    reached_repeats: int  # PX4 repeats MISSION_ITEM_REACHED
    reached_for_final_land: bool
    cruise_speed_ms: float
    climb_speed_ms: float
    descent_speed_ms: float
    acceptance_radius_m: float
    item_acceptance_radius_used: bool  # ArduCopter stores no per-item radius
    rtl_alt_m: float
    takeoff_alt_m: float
    prearm_s: float  # simulated seconds after boot until the EKF has a position (checks pass)
    arm_refused_text: str
    arm_refused_result: int
    gcs_failsafe_s: float
    gcs_failsafe_hold_s: float  # PX4 holds COM_FAIL_ACT_T before its action; ArduPilot 0
    fence_inside_all: bool  # ArduPilot: inside every inclusion zone; PX4: inside any
    supported_frames: frozenset[int] = field(default_factory=frozenset)
    staged_boot: bool = False  # ArduCopter: boot, GPS fix, home, EKF position (sitl_mock.readiness)
    position_modes: frozenset[str] = field(default_factory=frozenset)  # modes that need a position
    reached_for_do_items: bool = False  # ArduCopter reports a DO item reached when it has run it
    land_disarms_first: bool = False  # ArduCopter: a mission LAND disarms, the mission restarts
    # ArduCopter's AUTO (not ArduPlane's): a change in the nav commands ahead restarts the
    # current one (ModeAuto::run, AP_Mission_ChangeDetector)
    restarts_nav_on_change: bool = False

    def mode_name(self, custom_mode: int) -> str | None:
        for name, number in self.modes.items():
            if number == custom_mode:
                return name
        return None


MAV_RESULT_ACCEPTED = 0
MAV_RESULT_TEMPORARILY_REJECTED = 1
MAV_RESULT_DENIED = 2
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_FAILED = 4

ID_HEARTBEAT = 0
ID_SYS_STATUS = 1
ID_SYSTEM_TIME = 2
ID_GPS_RAW_INT = 24
ID_ATTITUDE = 30
ID_GLOBAL_POSITION_INT = 33
ID_MISSION_CURRENT = 42
ID_VFR_HUD = 74
ID_HOME_POSITION = 242
ID_EXTENDED_SYS_STATE = 245

ARDUPILOT = Flavour(
    name="ardupilot",
    autopilot=MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes=COPTER_MODES,
    mode_behaviour={"AUTO": BEHAVIOUR_MISSION, "RTL": BEHAVIOUR_RTL, "LAND": BEHAVIOUR_LAND},
    boot_mode="STABILIZE",
    mission_mode="AUTO",
    hold_mode="LOITER",
    rtl_mode="RTL",
    land_mode="LAND",
    takeoff_mode=None,
    # ArduCopter arms in manual and GUIDED modes but not AUTO/RTL/LAND ("Mode not armable").
    armable_modes=frozenset({"STABILIZE", "ALT_HOLD", "GUIDED", "LOITER", "POSHOLD"}),
    capabilities=(CAP_MISSION_FLOAT | CAP_PARAM_FLOAT | CAP_MISSION_INT | CAP_COMMAND_INT
                  | CAP_MAVLINK2 | CAP_MISSION_FENCE | CAP_MISSION_RALLY | CAP_PARAM_ENCODE_C_CAST),
    # AP_Mission on SITL storage: 650 items incl. home; fence and rally stores are small.
    item_limits={MissionType.MISSION: 650, MissionType.FENCE: 84, MissionType.RALLY: 10},
    home_at_seq0=True,
    partial_writes=True,
    legacy_item_requests=True,
    rerequest_s=1.0,  # MissionItemProtocol::update: 1000 ms + stream slowdown
    transfer_timeout_s=8.0,  # upload_timeout_ms
    streams_at_boot={},  # SRn_* streams stay off until a GCS asks
    reached_repeats=0,
    reached_for_final_land=True,  # verify_RTL: reached on touchdown, then disarm (not a LAND)
    cruise_speed_ms=5.0,  # WPNAV_SPEED 500 cm/s
    climb_speed_ms=2.5,  # WPNAV_SPEED_UP 250 cm/s
    descent_speed_ms=0.5,  # LAND_SPEED 50 cm/s
    acceptance_radius_m=2.0,  # WPNAV_RADIUS 200 cm
    item_acceptance_radius_used=False,
    rtl_alt_m=15.0,  # RTL_ALT 1500 cm
    takeoff_alt_m=2.5,
    prearm_s=10.0,  # the EKF position; SITL takes 41.3 s (sitl_mock.readiness scales its stages)
    arm_refused_text="Arm: Need Position Estimate",  # one of several (readiness.arm_refusal)
    arm_refused_result=MAV_RESULT_FAILED,
    gcs_failsafe_s=5.0,  # FS_GCS_TIMEOUT 5 s, FS_GCS_ENABLE=1 (RTL)
    gcs_failsafe_hold_s=0.0,
    fence_inside_all=True,
    supported_frames=frozenset({0, 2, 3, 5, 6, 10, 11}),
    staged_boot=True,
    # Mode::requires_GPS() in ArduCopter/mode.h
    position_modes=frozenset({"AUTO", "GUIDED", "LOITER", "RTL", "POSHOLD", "BRAKE"}),
    reached_for_do_items=True,
    land_disarms_first=True,
    restarts_nav_on_change=True,
)

PX4 = Flavour(
    name="px4",
    autopilot=MAV_AUTOPILOT_PX4,
    modes=PX4_MODES,
    mode_behaviour={"AUTO.MISSION": BEHAVIOUR_MISSION, "AUTO.RTL": BEHAVIOUR_RTL,
                    "AUTO.LAND": BEHAVIOUR_LAND, "AUTO.TAKEOFF": BEHAVIOUR_TAKEOFF},
    boot_mode="AUTO.LOITER",
    mission_mode="AUTO.MISSION",
    hold_mode="AUTO.LOITER",
    rtl_mode="AUTO.RTL",
    land_mode="AUTO.LAND",
    takeoff_mode="AUTO.TAKEOFF",
    armable_modes=frozenset({"MANUAL", "ALTCTL", "POSCTL", "STABILIZED", "AUTO.LOITER",
                             "AUTO.MISSION", "AUTO.TAKEOFF", "AUTO.READY"}),
    capabilities=(CAP_MISSION_FLOAT | CAP_PARAM_FLOAT | CAP_MISSION_INT | CAP_COMMAND_INT
                  | CAP_MAVLINK2 | CAP_MISSION_FENCE | CAP_MISSION_RALLY | CAP_PARAM_ENCODE_BYTEWISE),
    # dataman: CONFIG_NUM_MISSION_ITMES_SUPPORTED, DM_KEY_FENCE_POINTS_MAX, DM_KEY_SAFE_POINTS_MAX
    item_limits={MissionType.MISSION: 1000, MissionType.FENCE: 64, MissionType.RALLY: 32},
    home_at_seq0=False,
    partial_writes=False,
    legacy_item_requests=False,
    rerequest_s=0.25,  # MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
    transfer_timeout_s=5.0,  # MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
    # The "normal" MAVLink mode's default streams (mavlink_main.cpp), Hz.
    streams_at_boot={ID_SYS_STATUS: 1.0, ID_SYSTEM_TIME: 1.0, ID_GPS_RAW_INT: 1.0,
                     ID_ATTITUDE: 15.0, ID_GLOBAL_POSITION_INT: 5.0, ID_HOME_POSITION: 0.5,
                     ID_EXTENDED_SYS_STATE: 1.0, ID_MISSION_CURRENT: 1.0, ID_VFR_HUD: 4.0},
    reached_repeats=10,  # "send the reached message another 10 times"
    reached_for_final_land=True,
    cruise_speed_ms=5.0,  # MPC_XY_CRUISE
    climb_speed_ms=1.5,  # MPC_TKO_SPEED
    descent_speed_ms=0.7,  # MPC_LAND_SPEED
    acceptance_radius_m=10.0,  # NAV_ACC_RAD (overridden by a waypoint's param2)
    item_acceptance_radius_used=True,
    rtl_alt_m=60.0,  # RTL_RETURN_ALT
    takeoff_alt_m=2.5,  # MIS_TAKEOFF_ALT
    prearm_s=5.0,
    arm_refused_text="Arming denied: Resolve system health failures first",
    arm_refused_result=MAV_RESULT_TEMPORARILY_REJECTED,
    gcs_failsafe_s=10.0,  # COM_DL_LOSS_T, NAV_DLL_ACT=2 (Return)
    gcs_failsafe_hold_s=5.0,  # COM_FAIL_ACT_T: hold before the failsafe action
    fence_inside_all=False,
    supported_frames=frozenset({0, 2, 3, 5, 6}),
)

FLAVOURS: dict[str, Flavour] = {"ardupilot": ARDUPILOT, "px4": PX4}
