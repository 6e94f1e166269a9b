"""What every mock firmware has, and the numbers the mock shares with the MAVLink standard.

`Firmware` is the base of the mock's autopilot flavours (`sitl_mock.flavour` lists them): its
class attributes are the firmware's defaults and answers, its methods the places where one
firmware behaves differently from another. The vehicle (`sitl_mock.vehicle.MockVehicle`)
asks its firmware and never which firmware it is; a subclass overrides what differs.
Protocol numbers (MAV_RESULT, message ids) are pymavlink's.
"""

from __future__ import annotations

import struct
from dataclasses import replace
from typing import TYPE_CHECKING, ClassVar

from uavmon.mavlink import storage
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem

if TYPE_CHECKING:
    from sitl_mock.flight import Flight
    from sitl_mock.mission_protocol import VehicleMissionProtocol
    from sitl_mock.params import Param, ParamTable
    from sitl_mock.readiness import Readiness
    from sitl_mock.vehicle import MockVehicle

# MAV_PROTOCOL_CAPABILITY bits this mock really implements.
CAP_MISSION_FLOAT = mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
CAP_PARAM_FLOAT = mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
CAP_MISSION_INT = mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
CAP_COMMAND_INT = mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
CAP_PARAM_ENCODE_BYTEWISE = mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
CAP_MAVLINK2 = mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
CAP_MISSION_FENCE = mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
CAP_MISSION_RALLY = mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
CAP_PARAM_ENCODE_C_CAST = mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
CAP_COMMON = (CAP_MISSION_FLOAT | CAP_PARAM_FLOAT | CAP_MISSION_INT | CAP_COMMAND_INT
              | CAP_MAVLINK2 | CAP_MISSION_FENCE | CAP_MISSION_RALLY)

# What each mode makes the vehicle do (the mock has no pilot sticks: manual modes hold).
BEHAVIOUR_HOLD, BEHAVIOUR_MISSION, BEHAVIOUR_RTL, BEHAVIOUR_LAND, BEHAVIOUR_TAKEOFF = (
    "hold", "mission", "rtl", "land", "takeoff")

MAV_RESULT_ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
MAV_RESULT_TEMPORARILY_REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
MAV_RESULT_DENIED = mavlink.MAV_RESULT_DENIED
MAV_RESULT_UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
MAV_RESULT_FAILED = mavlink.MAV_RESULT_FAILED

ID_HEARTBEAT = mavlink.MAVLINK_MSG_ID_HEARTBEAT
ID_SYS_STATUS = mavlink.MAVLINK_MSG_ID_SYS_STATUS
ID_SYSTEM_TIME = mavlink.MAVLINK_MSG_ID_SYSTEM_TIME
ID_GPS_RAW_INT = mavlink.MAVLINK_MSG_ID_GPS_RAW_INT
ID_ATTITUDE = mavlink.MAVLINK_MSG_ID_ATTITUDE
ID_GLOBAL_POSITION_INT = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
ID_MISSION_CURRENT = mavlink.MAVLINK_MSG_ID_MISSION_CURRENT
ID_VFR_HUD = mavlink.MAVLINK_MSG_ID_VFR_HUD
ID_HOME_POSITION = mavlink.MAVLINK_MSG_ID_HOME_POSITION
ID_EXTENDED_SYS_STATE = mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE

SEV_CRITICAL, SEV_WARNING, SEV_INFO = (mavlink.MAV_SEVERITY_CRITICAL, mavlink.MAV_SEVERITY_WARNING,
                                       mavlink.MAV_SEVERITY_INFO)
MAV_STATE_BOOT, MAV_STATE_STANDBY = mavlink.MAV_STATE_BOOT, mavlink.MAV_STATE_STANDBY
MAV_STATE_ACTIVE, MAV_STATE_CRITICAL = mavlink.MAV_STATE_ACTIVE, mavlink.MAV_STATE_CRITICAL
MAV_PARAM_TYPE_INT32 = mavlink.MAV_PARAM_TYPE_INT32
MAV_PARAM_TYPE_REAL32 = mavlink.MAV_PARAM_TYPE_REAL32


class Firmware:
    """One autopilot family as a ground station sees it. Subclasses set every constant."""

    name: ClassVar[str]  # the --autopilot name
    autopilot: ClassVar[int]  # HEARTBEAT.autopilot
    mav_type: ClassVar[int] = mavlink.MAV_TYPE_QUADROTOR  # HEARTBEAT.type: what the vehicle is
    mission_protocol: ClassVar[type[VehicleMissionProtocol]]  # how it answers the mission protocol
    modes: ClassVar[dict[str, int]]
    mode_behaviour: ClassVar[dict[str, str]]
    boot_mode: ClassVar[str]
    mission_mode: ClassVar[str]  # the mode that flies the uploaded mission
    hold_mode: ClassVar[str]  # where a finished mission or a failsafe hold leaves the vehicle
    rtl_mode: ClassVar[str]
    land_mode: ClassVar[str | None]  # ArduPlane has none: a mission's NAV_LAND lands it
    takeoff_mode: ClassVar[str | None]  # PX4 has AUTO.TAKEOFF; ArduCopter takes off in GUIDED
    armable_modes: ClassVar[frozenset[str]]
    position_modes: ClassVar[frozenset[str]] = frozenset()  # modes that need a position
    capabilities: ClassVar[int]
    firmware_version: ClassVar[int]  # AUTOPILOT_VERSION.flight_sw_version
    usb_ids: ClassVar[tuple[int, int]]  # AUTOPILOT_VERSION vendor and product id
    item_limits: ClassVar[dict[int, int]]
    supported_frames: ClassVar[frozenset[int]]
    home_at_seq0: ClassVar[bool]
    partial_writes: ClassVar[bool]
    legacy_item_requests: ClassVar[bool]  # ArduPilot asks for items with MISSION_REQUEST
    rerequest_s: ClassVar[float]
    transfer_timeout_s: ClassVar[float]
    streams_at_boot: ClassVar[dict[int, float]] = {}  # message id -> Hz before any GCS asks
    reached_repeats: ClassVar[int] = 0  # PX4 repeats MISSION_ITEM_REACHED
    reached_for_final_land: ClassVar[bool] = True
    reached_for_do_items: ClassVar[bool] = False  # ArduCopter reports a DO item reached once run
    land_disarms_first: ClassVar[bool] = False  # ArduCopter: a mission LAND disarms first
    land_completes_mission: ClassVar[bool] = True  # ArduPlane: a LAND is never verified, it stays current
    # ArduCopter's AUTO (not ArduPlane's): a change in the nav commands ahead restarts the
    # current one (ModeAuto::run, AP_Mission_ChangeDetector)
    restarts_nav_on_change: ClassVar[bool] = False
    zero_alt_keeps_altitude: ClassVar[bool] = False  # ArduPilot: a waypoint at altitude 0 keeps it
    cruise_speed_ms: ClassVar[float]
    climb_speed_ms: ClassVar[float]
    descent_speed_ms: ClassVar[float]
    # a landing above 10 m: ArduCopter WPNAV_SPEED_DN, PX4 MPC_Z_V_AUTO_DN
    # (None: descent_speed_ms all the way)
    fast_descent_speed_ms: ClassVar[float | None] = 1.5
    battery_family: ClassVar[str]  # whose battery parameters and failsafe: "ardupilot" or "px4"
    acceptance_radius_m: ClassVar[float]
    item_acceptance_radius_used: ClassVar[bool]  # ArduCopter stores no per-item radius
    rtl_alt_m: ClassVar[float]
    takeoff_alt_m: ClassVar[float]
    prearm_s: ClassVar[float]  # simulated seconds after boot until the EKF has a position
    staged_boot: ClassVar[bool] = False  # boot, GPS fix, home, EKF position (sitl_mock.readiness)
    gcs_failsafe_s: ClassVar[float]
    gcs_failsafe_hold_s: ClassVar[float] = 0.0  # PX4 holds COM_FAIL_ACT_T before its action
    fence_inside_all: ClassVar[bool]  # ArduPilot: inside every inclusion zone; PX4: inside any
    int_params_bytewise: ClassVar[bool] = False  # PX4 sends int32 params as their bytes
    resumes_stored_current: ClassVar[bool] = False  # PX4 resumes at its stored current item
    saves_current_item: ClassVar[bool] = False  # PX4 keeps the current item in dataman
    # Answers and texts (STATUSTEXT) that differ only in their words or numbers.
    arm_refused_text: ClassVar[str]
    arm_refused_result: ClassVar[int]
    mode_refused_result: ClassVar[int]
    unknown_mode_result: ClassVar[int]  # DO_SET_MODE / SET_MODE with a number it does not know
    bad_number_result: ClassVar[int]  # a command with NaN or inf where an integer is due
    arm_text: ClassVar[str]
    disarm_text: ClassVar[str]
    auto_disarm_text: ClassVar[str]
    disarm_in_air_text: ClassVar[str]
    disarm_in_air_result: ClassVar[int]
    preflight_disarm_param: ClassVar[str | None]  # seconds armed on the ground before it disarms
    failsafe_cleared_text: ClassVar[str]
    current_out_of_range_text: ClassVar[str]
    current_out_of_range_result: ClassVar[int]
    current_refused_while_uploading: ClassVar[bool] = False  # PX4: "WPM: IGN WP CURR CMD: Busy"
    reposition_refused_result: ClassVar[int]
    reposition_mode: ClassVar[str | None] = None  # the mode DO_REPOSITION needs (ArduPilot GUIDED)
    reposition_enters_hold: ClassVar[bool] = False  # PX4 repositions in AUTO.LOITER
    follows_position_targets: ClassVar[bool] = False  # SET_POSITION_TARGET_GLOBAL_INT in GUIDED
    heartbeat_on_change: ClassVar[bool] = False  # ArduPilot: a HEARTBEAT at once on a mode change
    same_mode_is_noop: ClassVar[bool] = False  # ArduPilot: setting the mode it is in re-runs nothing
    mission_waits_in_auto: ClassVar[bool] = False  # ArduPilot: AUTO holds its first item until flyable
    resets_home_on_arm: ClassVar[bool] = False  # ArduPilot: home moves to where it arms, and is sent
    arming_starts_mission: ClassVar[bool] = False  # PX4: arming in AUTO.MISSION flies it
    disarm_resets_mission: ClassVar[bool] = False  # AP_Arming::disarm resets the mission
    reports_disarm_at_once: ClassVar[bool] = False  # ArduPilot: MISSION_CURRENT + HEARTBEAT follow

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    # ------------------------------------------------------------------ names and numbers
    def mode_name(self, custom_mode: int) -> str | None:
        for name, number in self.modes.items():
            if number == custom_mode:
                return name
        return None

    def custom_mode_of_command(self, main: int, sub: int) -> int:
        """The HEARTBEAT custom_mode DO_SET_MODE's param2/param3 name (ArduPilot: param2)."""
        return main

    @property
    def storage_kind(self) -> storage.StorageKind:
        """The firmware storage model its mission follows (`uavmon.mavlink.storage`)."""
        return storage.kind_for(self.autopilot, self.mav_type)

    def stored_form(self, item: MissionItem) -> MissionItem:
        """The item as a later download returns it (before `current` is filled in)."""
        return storage.stored_form(replace(item, current=0), self.storage_kind)

    def check_item(self, item: MissionItem, mission_type: int, last_seq: int | None,
                   on_board: int) -> int:
        """MAV_MISSION_RESULT for one uploaded item (`last_seq`: the last seq of its upload;
        `on_board`: the items kept around a partial write)."""
        raise NotImplementedError

    def make_flight(self, home_amsl_m: float = 0.0) -> Flight:
        """The airframe at its default speeds (a multicopter: straight legs and hovers) over
        a field `home_amsl_m` high."""
        from sitl_mock.flight import Flight, Performance

        return Flight(Performance(self.cruise_speed_ms, self.climb_speed_ms, self.descent_speed_ms,
                                  self.fast_descent_speed_ms))

    # ------------------------------------------------------------------ parameters
    def default_params(self, sysid: int) -> list[Param]:
        """The parameter table, in the order PARAM_REQUEST_LIST sends it."""
        raise NotImplementedError

    def wire_param(self, param: Param) -> float:
        """PARAM_VALUE.param_value: a C cast to float, or an int32's bytes (PX4)."""
        if param.type == MAV_PARAM_TYPE_INT32 and self.int_params_bytewise:
            return struct.unpack("<f", struct.pack("<i", int(param.value)))[0]
        return float(param.value)

    def rtl_params(self, params: ParamTable) -> tuple[float, float]:
        """(return altitude above home in m, loiter seconds over home before landing)."""
        raise NotImplementedError

    def acceptance_default(self, params: ParamTable) -> float:
        """The waypoint acceptance radius (m) a GUIDED goto or reposition uses."""
        raise NotImplementedError

    def apply_param(self, flight: Flight, name: str, value: float) -> None:
        """What a PARAM_SET of the firmware's own airframe parameters changes (speeds and radii
        every firmware shares are applied by the vehicle's parameter server)."""

    def gcs_failsafe_enabled(self, params: ParamTable) -> bool:
        """Whether losing the ground station triggers the failsafe (the vehicle's option aside)."""
        return True

    # ------------------------------------------------------------------ telemetry
    def gps_report(self, ready: Readiness, now: float) -> dict[str, object]:
        """Snapshot fields of the GPS and EKF as the firmware reports them during boot."""
        healthy = ready.position_ok(now)
        return {"gps_fix": 3 if healthy else 1, "gps_sats": 12 if healthy else 3,
                "position_known": True, "home_known": True, "ekf_flags": None,
                "mission_mode_off": 2}

    def base_mode_flags(self, guided: bool) -> int:
        """HEARTBEAT.base_mode bits besides CUSTOM, STABILIZE and ARMED."""
        return mavlink.MAV_MODE_FLAG_GUIDED_ENABLED if guided else 0

    def system_status(self, v: MockVehicle, now: float) -> int:
        """HEARTBEAT.system_status."""
        if not v.readiness.position_ok(now):
            return MAV_STATE_BOOT
        if v.in_failsafe:
            return MAV_STATE_CRITICAL
        return MAV_STATE_ACTIVE if v.armed else MAV_STATE_STANDBY

    # ------------------------------------------------------------------ behaviour hooks
    def executing_seq(self, v: MockVehicle) -> int | None:
        """The seq a read-back marks `current` (`MissionHost.executing_seq`)."""
        raise NotImplementedError

    def mission_replaced(self, v: MockVehicle, items: list[MissionItem], current: int | None,
                         was_running: bool, now: float) -> None:
        """What a committed mission upload does to the mission being flown."""
        raise NotImplementedError

    def on_reached(self, v: MockVehicle, seq: int, t: float) -> None:
        """Tell the ground stations that item `seq` was reached at `t`."""
        raise NotImplementedError

    def on_item_started(self, v: MockVehicle, seq: int, item: MissionItem) -> None:
        """An item begins (ArduPilot says so in a STATUSTEXT)."""

    def on_mission_complete(self, v: MockVehicle, t: float) -> None:
        raise NotImplementedError

    def on_touchdown(self, v: MockVehicle, t: float) -> None:
        raise NotImplementedError

    def mode_refusals(self, v: MockVehicle, name: str) -> list[tuple[str, int]]:
        """Why the vehicle refuses to enter mode `name` now: (STATUSTEXT, severity) pairs."""
        raise NotImplementedError

    def arm_refusal(self, v: MockVehicle) -> str | None:
        """The STATUSTEXT of a refused (not forced) arm command, or None if it may arm."""
        raise NotImplementedError

    def airframe_prearm_failure(self, v: MockVehicle) -> str | None:
        """A pre-arm check of this airframe's own ("Arm: ..."), beside the common ones."""
        return None

    def mode_entered(self, v: MockVehicle, name: str, now: float) -> None:
        """What entering mode `name` does beyond its behaviour (nothing by default)."""

    def takeoff_command(self, v: MockVehicle, alt: float) -> int:
        """MAV_CMD_NAV_TAKEOFF with param7 `alt`."""
        raise NotImplementedError

    def mission_start(self, v: MockVehicle, first: int, last: int) -> int:
        """MAV_CMD_MISSION_START."""
        raise NotImplementedError

    def gcs_failsafe(self, v: MockVehicle, now: float) -> None:
        """The ground station went quiet while flying."""
        raise NotImplementedError
