"""The parameters a ground station reads at connect, and the ones that steer the mock.

QGroundControl and MAVProxy fetch the whole list when they connect and MAVSDK reads a few, so
the vehicle answers PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET with the real names
and default values of the settings this mock honours (speeds, radii, RTL, failsafe). Setting
one changes the behaviour from then on. ArduPilot sends values C-cast to float
(PARAM_ENCODE_C_CAST); PX4 sends integers bytewise in the float (PARAM_ENCODE_BYTEWISE).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from sitl_mock.flavour import Flavour

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9


@dataclass
class Param:
    name: str
    value: float
    type: int = MAV_PARAM_TYPE_REAL32


def _ardupilot_defaults(f: Flavour, sysid: int) -> list[Param]:
    i = MAV_PARAM_TYPE_INT32
    return [
        Param("SYSID_THISMAV", sysid, i),
        Param("SYSID_MYGCS", 255, i),
        Param("FRAME_CLASS", 1, i),
        Param("WPNAV_SPEED", f.cruise_speed_ms * 100),
        Param("WPNAV_SPEED_UP", f.climb_speed_ms * 100),
        Param("WPNAV_SPEED_DN", 150.0),
        Param("WPNAV_RADIUS", f.acceptance_radius_m * 100),
        Param("LAND_SPEED", f.descent_speed_ms * 100, i),
        Param("RTL_ALT", f.rtl_alt_m * 100, i),
        Param("RTL_LOIT_TIME", 5000, i),
        Param("FS_GCS_ENABLE", 1, i),
        Param("FS_GCS_TIMEOUT", f.gcs_failsafe_s),
        Param("DISARM_DELAY", 10, i),
        Param("ARMING_CHECK", 1, i),
        Param("FENCE_ENABLE", 0, i),
        Param("FENCE_ALT_MAX", 100.0),
        Param("MIS_TOTAL", 0, i),
        Param("MIS_RESTART", 0, i),
    ]


def _px4_defaults(f: Flavour, sysid: int) -> list[Param]:
    i = MAV_PARAM_TYPE_INT32
    return [
        Param("MAV_SYS_ID", sysid, i),
        Param("MAV_TYPE", 2, i),
        Param("MPC_XY_CRUISE", f.cruise_speed_ms),
        Param("MPC_TKO_SPEED", f.climb_speed_ms),
        Param("MPC_LAND_SPEED", f.descent_speed_ms),
        Param("NAV_ACC_RAD", f.acceptance_radius_m),
        Param("MIS_TAKEOFF_ALT", f.takeoff_alt_m),
        Param("RTL_RETURN_ALT", f.rtl_alt_m),
        Param("RTL_LAND_DELAY", 0.0),
        Param("NAV_DLL_ACT", 2, i),
        Param("COM_DL_LOSS_T", f.gcs_failsafe_s, i),
        Param("COM_FAIL_ACT_T", f.gcs_failsafe_hold_s),
        Param("COM_DISARM_PRFLT", 10.0),
        Param("COM_DISARM_LAND", 2.0),
        Param("GF_MAX_VER_DIST", 0.0),
    ]


class ParamTable:
    """Ordered parameters with the flavour's wire encoding."""

    def __init__(self, flavour: Flavour, sysid: int, extra: list[Param] | None = None) -> None:
        self.flavour = flavour
        make = _ardupilot_defaults if flavour.name == "ardupilot" else _px4_defaults
        defaults = make(flavour, sysid) + list(extra or ())
        self.params = {p.name: p for p in defaults}
        self.order = [p.name for p in defaults]

    def __getitem__(self, name: str) -> float:
        return self.params[name].value

    def index(self, name: str) -> int:
        return self.order.index(name)

    def by_index(self, index: int) -> Param | None:
        return self.params[self.order[index]] if 0 <= index < len(self.order) else None

    def wire_value(self, p: Param) -> float:
        if p.type == MAV_PARAM_TYPE_INT32 and self.flavour.name == "px4":
            return struct.unpack("<f", struct.pack("<i", int(p.value)))[0]
        return float(p.value)

    def decode_set(self, p: Param, wire: float) -> float | None:
        """The value a PARAM_SET carries, or None when it is not a number this param can take."""
        if p.type == MAV_PARAM_TYPE_INT32 and self.flavour.name == "px4":
            return float(struct.unpack("<i", struct.pack("<f", wire))[0])
        if not math.isfinite(wire):
            return None
        return float(int(wire)) if p.type == MAV_PARAM_TYPE_INT32 else float(wire)
