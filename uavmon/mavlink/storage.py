"""What an autopilot stores of a mission item: the item exactly as a later download returns it.

Verification compares `stored_form(sent)` with the read-back field by field, and the mock
vehicle stores items through the same function, so both ends agree with the firmware. The
ArduPilot model is measured on SITL (`tools/measure_storage.py`, fixtures in
`tests/fixtures/storage/`); the rules, as ArduPilot's mission storage (AP_Mission) has them:

* every item is packed into 15 bytes: a 16-bit `p1` and a 12-byte content, which is either a
  location (lat/lon as sent, altitude in whole centimetres, relative/terrain flags) or a
  command-specific struct of small ints and floats. What does not fit is dropped, so most
  params come back 0; a float stored into an int field is truncated toward zero and wraps
  (NaN and out-of-range values become 0), as a C conversion does on the SITL's x86-64;
* a copter NAV_WAYPOINT keeps only its hold time (uint16 seconds); a plane NAV_WAYPOINT keeps
  acceptance radius and pass-by distance as whole metres clamped to 255, and no hold time;
* commands with a location come back in MAV_FRAME_GLOBAL, _RELATIVE_ALT or _TERRAIN_ALT (never
  the `_INT` twin, never MAV_FRAME_MISSION); commands without one in frame 0 with x=y=z=0;
* autocontinue comes back 1.

PX4 (as the mock models it): a waypoint's yaw is wrapped to [0, 360) and its param3 zeroed.
Generic: kept as sent.
"""

from __future__ import annotations

import enum
import math
import struct
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from uavmon.mavlink.codec import has_location
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem


class StorageKind(enum.Enum):
    """Which storage model applies: decided by HEARTBEAT.autopilot and .type."""

    ARDUCOPTER = "arducopter"  # every ArduPilot vehicle built without the plane flag
    ARDUPLANE = "arduplane"
    PX4 = "px4"
    GENERIC = "generic"


# ArduPlane reports fixed wing, a quadplane one of the VTOL types.
_PLANE_TYPES = frozenset({mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_TYPE_VTOL_DUOROTOR,
                          mavlink.MAV_TYPE_VTOL_QUADROTOR, mavlink.MAV_TYPE_VTOL_TILTROTOR})


def kind_for(autopilot: int, mav_type: int = 0) -> StorageKind:
    """The storage model of a vehicle, from its HEARTBEAT's autopilot and type."""
    if autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA:
        return StorageKind.ARDUPLANE if mav_type in _PLANE_TYPES else StorageKind.ARDUCOPTER
    if autopilot == mavlink.MAV_AUTOPILOT_PX4:
        return StorageKind.PX4
    return StorageKind.GENERIC


def f32(value: float) -> float:
    """A value as a float32 holds it (the wire's and the firmware's precision)."""
    try:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    except (OverflowError, struct.error):
        return math.copysign(math.inf, value)


def _c_int(value: float, bits: int, signed: bool = False) -> int:
    """A C float -> int conversion on x86-64 (cvttss2si, then the low `bits`)."""
    v = f32(value)
    whole = -(2 ** 31) if not math.isfinite(v) or abs(v) >= 2 ** 31 else math.trunc(v)
    low = whole & ((1 << bits) - 1)
    return low - (1 << bits) if signed and low >= 1 << (bits - 1) else low


def _u16(v: float) -> int:
    return _c_int(v, 16)


def _u8(v: float) -> int:
    return _c_int(v, 8)


def _sign(negative: bool, value: float) -> float:
    return -value if negative else value


def _cmin(a: float, b: float) -> float:
    """ArduPilot's MIN(a, b): `a < b ? a : b` (so a NaN second argument wins)."""
    return a if a < b else b


Params = tuple[float, float, float, float]
_ParamRule = Callable[[Params, bool], Params]


def _waypoint(p: Params, plane: bool) -> Params:
    if not plane:
        return (float(_u16(p[0])), 0.0, 0.0, 0.0)  # hold time, whole seconds
    accept, pass_by = min(255, _u16(p[1])), min(255, _u16(p[2]))
    return (0.0, float(accept), float(pass_by), 0.0)


def _loiter_unlim(p: Params, plane: bool) -> Params:
    return (0.0, 0.0, _sign(p[2] < 0, float(_u16(abs(f32(p[2]))))), 0.0)


def _loiter_turns(p: Params, plane: bool) -> Params:
    turns = f32(p[0])
    fraction = 0 < turns < 1
    if fraction:
        turns = f32(turns * 256.0)
    radius = abs(f32(p[2]))
    big = radius > 255
    packed = _u16(_cmin(255.0, turns)) | (_u8(_cmin(255.0, f32(radius * 0.1)) if big else radius) << 8)
    packed &= 0xFFFF
    out_turns = float(packed & 0xFF) / (256.0 if fraction else 1.0)
    out_radius = _sign(p[2] < 0, float(packed >> 8)) * (10.0 if big else 1.0)
    return (f32(out_turns), 0.0, out_radius, 1.0 if p[3] > 0 else 0.0)


def _loiter_time(p: Params, plane: bool) -> Params:
    return (float(_u16(p[0])), 0.0, -1.0 if p[2] < 0 else 1.0, 1.0 if p[3] > 0 else 0.0)


def _land(p: Params, plane: bool) -> Params:
    ccw = not math.isnan(p[3]) and f32(p[3]) <= -np.finfo(np.float32).eps
    return (float(_u16(p[0])), 0.0, 0.0, -1.0 if ccw else 1.0)


def _p1_only(p: Params, plane: bool) -> Params:
    return (float(_u16(p[0])), 0.0, 0.0, 0.0)


def _loiter_to_alt(p: Params, plane: bool) -> Params:
    return (0.0, _sign(p[1] < 0, float(_u16(abs(f32(p[1]))))), 0.0, 1.0 if p[3] > 0 else 0.0)


def _nothing(p: Params, plane: bool) -> Params:
    return (0.0, 0.0, 0.0, 0.0)


def _float_p1(p: Params, plane: bool) -> Params:
    return (f32(p[0]), 0.0, 0.0, 0.0)


def _condition_yaw(p: Params, plane: bool) -> Params:
    return (f32(p[0]), f32(p[1]), float(_c_int(p[2], 8, signed=True)), float(_u8(p[3])))


def _jump(p: Params, plane: bool) -> Params:
    return (float(_u16(p[0])), float(_c_int(p[1], 16, signed=True)), 0.0, 0.0)


def _change_speed(p: Params, plane: bool) -> Params:
    return (float(_u8(p[0])), f32(p[1]), f32(p[2]), 0.0)


def _two_u8(p: Params, plane: bool) -> Params:
    return (float(_u8(p[0])), float(_u8(p[1])), 0.0, 0.0)


def _set_servo(p: Params, plane: bool) -> Params:
    return (float(_u8(p[0])), float(_u16(p[1])), 0.0, 0.0)


def _cam_trigger_distance(p: Params, plane: bool) -> Params:
    return (f32(p[0]), 0.0, float(_u8(p[2])), 0.0)


_C = mavlink
# What AP_Mission keeps of each command's params (mavlink_int_to_mission_cmd and back).
_ARDUPILOT_PARAMS: dict[int, _ParamRule] = {
    _C.MAV_CMD_NAV_WAYPOINT: _waypoint,
    _C.MAV_CMD_NAV_LOITER_UNLIM: _loiter_unlim,
    _C.MAV_CMD_NAV_LOITER_TURNS: _loiter_turns,
    _C.MAV_CMD_NAV_LOITER_TIME: _loiter_time,
    _C.MAV_CMD_NAV_RETURN_TO_LAUNCH: _nothing,
    _C.MAV_CMD_NAV_LAND: _land,
    _C.MAV_CMD_NAV_TAKEOFF: _p1_only,  # plane: minimum pitch; a copter keeps it too, unused
    _C.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT: _p1_only,
    _C.MAV_CMD_NAV_LOITER_TO_ALT: _loiter_to_alt,
    _C.MAV_CMD_NAV_SPLINE_WAYPOINT: _p1_only,
    _C.MAV_CMD_NAV_GUIDED_ENABLE: _p1_only,
    _C.MAV_CMD_CONDITION_DELAY: _float_p1,
    _C.MAV_CMD_CONDITION_DISTANCE: _float_p1,
    _C.MAV_CMD_CONDITION_YAW: _condition_yaw,
    _C.MAV_CMD_DO_JUMP: _jump,
    _C.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    _C.MAV_CMD_DO_SET_HOME: _p1_only,
    _C.MAV_CMD_DO_SET_RELAY: _two_u8,
    _C.MAV_CMD_DO_SET_SERVO: _set_servo,
    _C.MAV_CMD_DO_LAND_START: _nothing,
    _C.MAV_CMD_DO_RETURN_PATH_START: _nothing,
    _C.MAV_CMD_DO_SET_ROI_LOCATION: _p1_only,
    _C.MAV_CMD_DO_SET_ROI_NONE: _p1_only,
    _C.MAV_CMD_DO_SET_ROI: _p1_only,
    _C.MAV_CMD_DO_SET_CAM_TRIGG_DIST: _cam_trigger_distance,
}


def _ardupilot_alt(z: float) -> float:
    """Altitude through AP_Mission's int32 centimetres and back (`z * 100.0f`, `alt * 0.01f`)."""
    cm = int(np.float32(z) * np.float32(100.0))
    return float(np.float32(cm) * np.float32(0.01))


def _ardupilot_frame(frame: int) -> int:
    if frame in (mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT):
        return mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT
    if frame in (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
        return mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    return mavlink.MAV_FRAME_GLOBAL


def _ardupilot_stored(item: MissionItem, plane: bool) -> MissionItem:
    rule = _ARDUPILOT_PARAMS.get(item.command)
    if rule is None:  # not modelled: params at float32, the location rules still apply
        params = tuple(f32(v) for v in item.params)
    else:
        params = rule(item.params, plane)
    p1, p2, p3, p4 = params
    stored = replace(item, param1=p1, param2=p2, param3=p3, param4=p4, current=0, autocontinue=1)
    if has_location(item.command):
        return replace(stored, frame=_ardupilot_frame(item.frame), z=_ardupilot_alt(item.z))
    if rule is None:
        return stored
    return replace(stored, frame=mavlink.MAV_FRAME_GLOBAL, x=0, y=0, z=0.0)


def _px4_stored(item: MissionItem) -> MissionItem:
    if item.command != mavlink.MAV_CMD_NAV_WAYPOINT:
        return item
    yaw = item.param4
    wrapped = f32(float(np.degrees(np.float32(np.radians(yaw)) % np.float32(2 * np.pi))))
    return replace(item, param3=0.0, param4=yaw if math.isnan(yaw) else wrapped)


def stored_form(item: MissionItem, kind: StorageKind) -> MissionItem:
    """`item` as a download from a vehicle of `kind` returns it (seq and mission type kept;
    `current` as the sender set it, except on ArduPilot, which stores no such flag)."""
    if kind is StorageKind.ARDUCOPTER:
        return _ardupilot_stored(item, plane=False)
    if kind is StorageKind.ARDUPLANE:
        if item.command == mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT:
            return item  # refused by the plane (MAV_MISSION_UNSUPPORTED): nothing is stored
        return _ardupilot_stored(item, plane=True)
    if kind is StorageKind.PX4:
        return _px4_stored(item)
    return item
