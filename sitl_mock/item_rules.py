"""How each autopilot judges and stores an uploaded mission item.

A ground station can tell these apart by downloading what it uploaded, so the mock mirrors
them: ArduPilot stores only the fields a copter uses (a waypoint keeps its hold time, whole
seconds, and drops param2-4; altitudes are kept in centimetres; `_INT` frames come back as
their plain twins), PX4 stores yaw wrapped to [0, 360) and zeroes params it does not use.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sitl_mock.flavour import Flavour
from uavmon.mission.items import MissionItem, MissionType

MAV_MISSION_ACCEPTED = 0
MAV_MISSION_ERROR = 1
MAV_MISSION_UNSUPPORTED_FRAME = 2
MAV_MISSION_UNSUPPORTED = 3
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_INVALID = 5
MAV_MISSION_INVALID_SEQUENCE = 13
MAV_MISSION_DENIED = 14
MAV_MISSION_OPERATION_CANCELLED = 15

FRAME_MISSION = 2
# Commands with a position (their frame matters and lat/lon are a location).
POSITIONAL = frozenset({16, 17, 18, 19, 21, 22, 31, 82, 84, 85, 195, 201,
                        5000, 5001, 5002, 5003, 5004, 5100})
NAV_COMMANDS = frozenset({16, 17, 18, 19, 20, 21, 22, 31, 82, 84, 85, 92, 93, 94})
MISSION_COMMANDS = NAV_COMMANDS | frozenset({
    112, 113, 114, 115, 177, 178, 179, 181, 183, 184, 189, 194, 195, 197, 201, 202, 203, 205,
    206, 211, 214, 218, 222, 2000, 2001, 2500, 2501, 1000, 1001})
FENCE_COMMANDS = frozenset({5000, 5001, 5002, 5003, 5004})
RALLY_COMMANDS = frozenset({5100})
COMMANDS_BY_TYPE = {MissionType.MISSION: MISSION_COMMANDS, MissionType.FENCE: FENCE_COMMANDS,
                    MissionType.RALLY: RALLY_COMMANDS}
PLAIN_FRAME = {5: 0, 6: 3, 11: 10}  # *_INT frame -> the frame ArduPilot reports back

# PX4 (parse_mavlink_mission_item) takes a command in a global frame only if it has a position,
# and in MAV_FRAME_MISSION only if it has none: RTL or DO_CHANGE_SPEED sent with frame 3 or 6,
# or a waypoint with frame 2, is MAV_MISSION_UNSUPPORTED.
PX4_GLOBAL_COMMANDS = frozenset({16, 17, 19, 21, 22, 31, 80, 84, 85, 195, 201, 212, 400, 4501,
                                 5000, 5001, 5002, 5003, 5004, 5100})
PX4_MISSION_FRAME_COMMANDS = frozenset({20, 80, 93, 112, 114, 177, 178, 179, 187, 189, 197, 198, 200,
                                        201, 203, 204, 205, 206, 211, 212, 214, 260, 400, 530, 534,
                                        1000, 1001, 2000, 2001, 2500, 2501, 3000, 42600})


def check_item(item: MissionItem, flavour: Flavour, mission_type: int) -> int:
    """MAV_MISSION_RESULT for one uploaded item, judged as the flavour does."""
    commands = COMMANDS_BY_TYPE.get(mission_type)
    if commands is None:
        return MAV_MISSION_INVALID
    if flavour.name == "px4":
        # PX4 rejects the frame before the command (parse_mavlink_mission_item).
        if item.frame not in flavour.supported_frames:
            return MAV_MISSION_UNSUPPORTED_FRAME
        by_frame = PX4_MISSION_FRAME_COMMANDS if item.frame == FRAME_MISSION else PX4_GLOBAL_COMMANDS
        if item.command not in commands or item.command not in by_frame:
            return MAV_MISSION_UNSUPPORTED
        return MAV_MISSION_ACCEPTED
    if item.command not in commands:
        return MAV_MISSION_UNSUPPORTED
    if item.command in POSITIONAL and item.frame not in flavour.supported_frames - {FRAME_MISSION}:
        return MAV_MISSION_UNSUPPORTED_FRAME
    return MAV_MISSION_ACCEPTED


def _f32(value: float) -> float:
    return float(np.float32(value))


def _ardupilot_alt(z: float) -> float:
    """Altitude through ArduPilot's int32 centimetres and back (`alt * 0.01f`)."""
    cm = int(np.float32(z) * np.float32(100.0))
    return float(np.float32(cm) * np.float32(0.01))


def stored_form(item: MissionItem, flavour: Flavour) -> MissionItem:
    """The item as a later download will return it (before `current` is filled in)."""
    item = replace(item, current=0)
    if flavour.name == "ardupilot":
        return _ardupilot_stored(item)
    return _px4_stored(item)


def _ardupilot_stored(item: MissionItem) -> MissionItem:
    item = replace(item, autocontinue=1)
    if item.command in POSITIONAL:
        item = replace(item, frame=PLAIN_FRAME.get(item.frame, item.frame), z=_ardupilot_alt(item.z))
    if item.command == 16:  # copter: p1 = hold seconds (uint16), no radius/pass-by/yaw
        return replace(item, param1=float(min(max(int(item.param1), 0), 65535)),
                       param2=0.0, param3=0.0, param4=0.0)
    if item.command in (20,):  # RTL has no location
        return replace(item, x=0, y=0, z=0.0, param1=0.0, param2=0.0, param3=0.0, param4=0.0)
    return item


def _px4_stored(item: MissionItem) -> MissionItem:
    if item.command == 16:
        yaw = item.param4
        yaw_wrapped = _f32(float(np.degrees(np.float32(np.radians(yaw)) % np.float32(2 * np.pi))))
        return replace(item, param3=0.0, param4=yaw if np.isnan(yaw) else yaw_wrapped)
    return item
