"""What differs between autopilots, so nothing above the MAVLink layer needs to know.

The flavour comes from HEARTBEAT.autopilot: 3 ArduPilot, 12 PX4, anything else *generic*
(for example a MAVSDK MissionRawServer, which reports 0). It decides:

* mission numbering: ArduPilot keeps home at seq 0 of the *mission* (not fence/rally) list,
  so uploads put a home item there and downloads strip it; PX4 has no home item;
* partial writes (MISSION_WRITE_PARTIAL_LIST): ArduPilot only; others re-upload the lot;
* what a change of the mission does to the item being flown: ArduPilot flies its copy to
  its end and then goes on in the new list, but ArduCopter restarts that item (its hold
  starts again) whenever one of its next three navigation commands changed, an append
  included ("Auto mission changed, restarted command", measured on SITL); PX4 (and, not
  knowing better, a generic vehicle) starts again at the upload's `current` item, its hold time included;
* whether an upload is staged (PX4) or written item by item as it arrives (ArduPilot's
  mission and rally lists), which decides what a failed upload leaves on board;
* flight modes: callers ask for a `FlightMode`; the flavour turns it into DO_SET_MODE
  parameters (ArduCopter custom modes GUIDED 4, AUTO 3, LOITER 5, RTL 6, LAND 9; ArduPlane
  AUTO 10, RTL 11, LOITER 12, TAKEOFF 13, GUIDED 15; PX4 main/sub modes AUTO.MISSION,
  AUTO.LOITER, AUTO.RTL, AUTO.LAND, AUTO.TAKEOFF) and reads them back from HEARTBEAT;
* takeoff: ArduCopter takes off in GUIDED with NAV_TAKEOFF's altitude *relative* to home;
  PX4 takes NAV_TAKEOFF's altitude *above mean sea level* and switches to AUTO.TAKEOFF;
* mission start: ArduPilot MAV_CMD_MISSION_START (it switches to AUTO itself); PX4 switches
  to AUTO.MISSION, as QGroundControl and MAVSDK do;
* a fixed wing's hold: ArduPlane circles a NAV_LOITER_TIME at WP_LOITER_RAD (AP_Mission keeps
  no radius for that item), and AP_L1_Control::loiter_radius widens it by EAS2TAS squared
  (NAVL1_LIM_BANK 0): 80 m set at a 1900-m AMSL loiter is a 96-m circle, flown ~107 m out on
  SITL. So the ground station sets WP_LOITER_RAD for the circle it wants at its altitude,
  and a cruise *airspeed* (ArduPlane keeps a ground speed only as a floor) of the ground speed
  it plans divided by EAS2TAS, the factor a true airspeed is above the equivalent one.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from uavmon.mavlink.errors import ModeUnavailable
from uavmon.mavlink.storage import StorageKind, kind_for
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionType


class FlightMode(enum.Enum):
    """Flavour-neutral flight modes the ground station asks for."""

    GUIDED = "guided"  # fly where the GCS says (ArduPilot GUIDED; PX4 hold)
    MISSION = "mission"  # fly the uploaded mission (ArduPilot AUTO; PX4 AUTO.MISSION)
    HOLD = "hold"  # stay where you are (ArduPilot LOITER; PX4 AUTO.LOITER)
    RTL = "rtl"
    LAND = "land"
    TAKEOFF = "takeoff"


@dataclass(frozen=True)
class ModeNumbers:
    """DO_SET_MODE parameters: custom mode (ArduPilot) or main/sub mode (PX4)."""

    main: int
    sub: int = 0


def eas2tas_squared(amsl_m: float) -> float:
    """1 / the standard atmosphere's density ratio at `amsl_m` (troposphere): how much wider
    ArduPlane flies a loiter circle than WP_LOITER_RAD there."""
    return 1.0 / (1.0 - 2.25577e-5 * amsl_m) ** 4.2559


class Flavour:
    """Generic MAVLink autopilot: no home item, no partial writes, no known modes."""

    name = "generic"
    partial_writes = False
    keeps_current_item_on_upload = False
    restarts_current_on_change = False  # a changed list starts the current item's hold again
    takeoff_altitude_is_amsl = False
    start_mission_with_command = True
    # A fixed wing cannot hover: it holds over a point by circling it (NAV_LOITER_TIME, not a
    # waypoint's hold time, which ArduPlane does not store), this far from the point.
    holds_by_circling = False
    hold_circle_radius_m = 0.0
    # ArduPlane ends a finished mission in RTL, flying off home: a hold that runs out before
    # the next item is on board costs the visit, so holds get slack and are ended on time by
    # the ground station (MAV_CMD_DO_SET_MISSION_CURRENT) instead.
    returns_at_list_end = False
    lands_into_landing_sequence = False  # ArduPlane: re-arming after a LAND needs a jump to the takeoff
    loiter_radius_param: str | None = None  # the parameter a circling hold's radius is set by
    loiter_radius_param_type = mavlink.MAV_PARAM_TYPE_INT16

    def __init__(self, mav_type: int = 0) -> None:
        self.mav_type = mav_type

    def home_offset(self, mission_type: int) -> int:
        """How many items the vehicle keeps in front of the caller's (ArduPilot's home)."""
        return 0

    def cruise_setting(self, ground_mps: float, amsl_m: float) -> float:
        """DO_CHANGE_SPEED's speed for flying over the ground at `ground_mps` (still air) at
        `amsl_m`: the ground speed itself, or a fixed wing's equivalent airspeed."""
        return ground_mps / math.sqrt(eas2tas_squared(amsl_m)) if self.holds_by_circling else ground_mps

    def writes_in_place(self, mission_type: int) -> bool:
        """True if a failed upload can leave a mix of old and new items on board."""
        return False

    @property
    def storage_kind(self) -> StorageKind:
        """Which firmware storage model a read-back follows (`uavmon.mavlink.storage`)."""
        return StorageKind.GENERIC

    def mode_numbers(self, mode: FlightMode) -> ModeNumbers:
        raise ModeUnavailable(f"a {self.name} autopilot has no known number for mode "
                              f"{mode.name}")

    def mode_of(self, custom_mode: int) -> FlightMode | None:
        """The neutral mode a HEARTBEAT custom_mode stands for (None if none)."""
        for mode in FlightMode:
            try:
                if self._same_mode(self.mode_numbers(mode), custom_mode):
                    return mode
            except ModeUnavailable:
                continue
        return None

    def mode_name(self, custom_mode: int) -> str:
        """The autopilot's own name for a custom_mode, for people."""
        return str(custom_mode)

    def _same_mode(self, numbers: ModeNumbers, custom_mode: int) -> bool:
        return custom_mode == numbers.main

    def set_mode_params(self, mode: FlightMode) -> tuple[float, float, float]:
        """param1..3 of MAV_CMD_DO_SET_MODE for `mode`."""
        numbers = self.mode_numbers(mode)
        return (float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(numbers.main),
                float(numbers.sub))

    def custom_mode_value(self, mode: FlightMode) -> int:
        """SET_MODE's custom_mode (the legacy message, for vehicles without DO_SET_MODE)."""
        return self.mode_numbers(mode).main


_COPTER_MODES = {"STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5,
                 "RTL": 6, "CIRCLE": 7, "LAND": 9, "DRIFT": 11, "SPORT": 13, "FLIP": 14,
                 "AUTOTUNE": 15, "POSHOLD": 16, "BRAKE": 17, "THROW": 18, "AVOID_ADSB": 19,
                 "GUIDED_NOGPS": 20, "SMART_RTL": 21, "FLOWHOLD": 22, "FOLLOW": 23,
                 "ZIGZAG": 24, "SYSTEMID": 25, "AUTOROTATE": 26, "AUTO_RTL": 27}
_PLANE_MODES = {"MANUAL": 0, "CIRCLE": 1, "STABILIZE": 2, "TRAINING": 3, "ACRO": 4, "FBWA": 5,
                "FBWB": 6, "CRUISE": 7, "AUTOTUNE": 8, "AUTO": 10, "RTL": 11, "LOITER": 12,
                "TAKEOFF": 13, "AVOID_ADSB": 14, "GUIDED": 15, "QSTABILIZE": 17, "QHOVER": 18,
                "QLOITER": 19, "QLAND": 20, "QRTL": 21}
_COPTER_NEUTRAL = {FlightMode.GUIDED: "GUIDED", FlightMode.MISSION: "AUTO",
                   FlightMode.HOLD: "LOITER", FlightMode.RTL: "RTL", FlightMode.LAND: "LAND",
                   FlightMode.TAKEOFF: "GUIDED"}
_PLANE_NEUTRAL = {FlightMode.GUIDED: "GUIDED", FlightMode.MISSION: "AUTO",
                  FlightMode.HOLD: "LOITER", FlightMode.RTL: "RTL", FlightMode.TAKEOFF: "TAKEOFF"}


ARDUPLANE_LOITER_RADIUS_M = 60.0  # WP_LOITER_RAD's default (a vehicle profile may set its own)



class ArduPilot(Flavour):
    """ArduPilot (copter numbers; plane numbers when the HEARTBEAT says fixed wing)."""

    name = "ArduPilot"
    partial_writes = True
    keeps_current_item_on_upload = True

    def __init__(self, mav_type: int = 0) -> None:
        super().__init__(mav_type)
        plane = mav_type == mavlink.MAV_TYPE_FIXED_WING
        self.restarts_current_on_change = not plane  # ArduCopter's AP_Mission_ChangeDetector
        self.holds_by_circling = plane
        self.hold_circle_radius_m = ARDUPLANE_LOITER_RADIUS_M if plane else 0.0
        self.loiter_radius_param = "WP_LOITER_RAD" if plane else None
        self.returns_at_list_end = plane  # Plane::exit_mission_callback
        # AP_Mission stays in its landing sequence after a plane's LAND (never verified) and
        # AP_Arming_Plane refuses to arm until the mission is sent to its takeoff.
        self.lands_into_landing_sequence = plane
        self._modes = _PLANE_MODES if plane else _COPTER_MODES
        self._neutral = _PLANE_NEUTRAL if plane else _COPTER_NEUTRAL

    def home_offset(self, mission_type: int) -> int:
        return 1 if mission_type == MissionType.MISSION else 0

    def loiter_setting(self, flown_m: float, amsl_m: float) -> float:
        """WP_LOITER_RAD (whole metres, rounded down: never wider) for a circle of `flown_m`
        flown at `amsl_m`."""
        return float(max(1, math.floor(flown_m / eas2tas_squared(amsl_m))))

    def flown_loiter_radius(self, setting: float, amsl_m: float) -> float:
        """The circle ArduPlane flies at `amsl_m` for WP_LOITER_RAD = `setting`."""
        return abs(setting) * eas2tas_squared(amsl_m)

    @property
    def storage_kind(self) -> StorageKind:
        return kind_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, self.mav_type)

    def writes_in_place(self, mission_type: int) -> bool:
        # AP_Mission and AP_Rally store each item as it arrives; fences are staged.
        return mission_type in (MissionType.MISSION, MissionType.RALLY)

    def mode_numbers(self, mode: FlightMode) -> ModeNumbers:
        name = self._neutral.get(mode)
        if name is None:
            raise ModeUnavailable(f"ArduPilot (MAV_TYPE {self.mav_type}) has no mode for "
                                  f"{mode.name}")
        return ModeNumbers(self._modes[name])

    def mode_of(self, custom_mode: int) -> FlightMode | None:
        name = self.mode_name(custom_mode)
        # TAKEOFF and GUIDED share GUIDED on a copter: report GUIDED.
        for mode, mode_name in self._neutral.items():
            if mode_name == name and mode is not FlightMode.TAKEOFF:
                return mode
        return FlightMode.TAKEOFF if self._neutral.get(FlightMode.TAKEOFF) == name else None

    def mode_name(self, custom_mode: int) -> str:
        for name, number in self._modes.items():
            if number == custom_mode:
                return name
        return f"MODE{custom_mode}"


# PX4 main modes and AUTO sub-modes (px4_custom_mode.h); custom_mode = main << 16 | sub << 24.
PX4_MAIN = {"MANUAL": 1, "ALTCTL": 2, "POSCTL": 3, "AUTO": 4, "ACRO": 5, "OFFBOARD": 6,
            "STABILIZED": 7, "RATTITUDE": 8}
PX4_AUTO_SUB = {"READY": 1, "TAKEOFF": 2, "LOITER": 3, "MISSION": 4, "RTL": 5, "LAND": 6,
                "RTGS": 7, "FOLLOW_TARGET": 8, "PRECLAND": 9, "VTOL_TAKEOFF": 10}
_PX4_NEUTRAL = {FlightMode.GUIDED: "LOITER", FlightMode.MISSION: "MISSION",
                FlightMode.HOLD: "LOITER", FlightMode.RTL: "RTL", FlightMode.LAND: "LAND",
                FlightMode.TAKEOFF: "TAKEOFF"}


def px4_custom_mode(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


class PX4(Flavour):
    """PX4: main/sub modes, takeoff altitude AMSL, no home item, no partial writes."""

    name = "PX4"
    takeoff_altitude_is_amsl = True
    start_mission_with_command = False

    @property
    def storage_kind(self) -> StorageKind:
        return StorageKind.PX4

    def mode_numbers(self, mode: FlightMode) -> ModeNumbers:
        return ModeNumbers(PX4_MAIN["AUTO"], PX4_AUTO_SUB[_PX4_NEUTRAL[mode]])

    def _same_mode(self, numbers: ModeNumbers, custom_mode: int) -> bool:
        return custom_mode == px4_custom_mode(numbers.main, numbers.sub)

    def mode_of(self, custom_mode: int) -> FlightMode | None:
        main = (custom_mode >> 16) & 0xFF
        sub = (custom_mode >> 24) & 0xFF
        if main != PX4_MAIN["AUTO"]:
            return None
        for mode in (FlightMode.MISSION, FlightMode.HOLD, FlightMode.RTL, FlightMode.LAND,
                     FlightMode.TAKEOFF):
            if PX4_AUTO_SUB[_PX4_NEUTRAL[mode]] == sub:
                return mode
        return None

    def mode_name(self, custom_mode: int) -> str:
        main = (custom_mode >> 16) & 0xFF
        sub = (custom_mode >> 24) & 0xFF
        main_name = next((n for n, v in PX4_MAIN.items() if v == main), f"MAIN{main}")
        if main_name != "AUTO":
            return main_name
        return "AUTO." + next((n for n, v in PX4_AUTO_SUB.items() if v == sub), f"SUB{sub}")

    def custom_mode_value(self, mode: FlightMode) -> int:
        numbers = self.mode_numbers(mode)
        return px4_custom_mode(numbers.main, numbers.sub)


def flavour_for(autopilot: int, mav_type: int = 0) -> Flavour:
    """The flavour for a HEARTBEAT's autopilot field."""
    if autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
        return ArduPilot(mav_type)
    if autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return PX4(mav_type)
    return Flavour(mav_type)
