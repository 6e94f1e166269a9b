"""How each autopilot judges an uploaded mission item: which commands, frames and params it takes.

The firmware classes call these (`Firmware.check_item`); what a firmware then stores of an
accepted item is uavmon's storage model (`Firmware.stored_form`, `uavmon.mavlink.storage`).
Results are pymavlink's MAV_MISSION_RESULT, through the shared codec (`uavmon.mavlink.codec`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from uavmon.mavlink import codec
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import FRAME_MISSION, MissionItem, MissionType

if TYPE_CHECKING:
    from sitl_mock.firmware import Firmware

NAV_COMMANDS = frozenset({16, 17, 18, 19, 20, 21, 22, 30, 31, 82, 84, 85, 92, 93, 94})
MISSION_COMMANDS = NAV_COMMANDS | frozenset({
    112, 113, 114, 115, 177, 178, 179, 181, 183, 184, 189, 194, 195, 197, 201, 202, 203, 205,
    206, 211, 214, 218, 222, 2000, 2001, 2500, 2501, 1000, 1001})
FENCE_COMMANDS = frozenset({5000, 5001, 5002, 5003, 5004})
RALLY_COMMANDS = frozenset({5100})
COMMANDS_BY_TYPE = {MissionType.MISSION: MISSION_COMMANDS, MissionType.FENCE: FENCE_COMMANDS,
                    MissionType.RALLY: RALLY_COMMANDS}

# PX4 (parse_mavlink_mission_item) takes a command in a global frame only if it has a position,
# and in MAV_FRAME_MISSION only if it has none: RTL or DO_CHANGE_SPEED sent with frame 3 or 6,
# or a waypoint with frame 2, is MAV_MISSION_UNSUPPORTED.
PX4_GLOBAL_COMMANDS = frozenset({16, 17, 19, 21, 22, 31, 80, 84, 85, 195, 201, 212, 400, 4501,
                                 5000, 5001, 5002, 5003, 5004, 5100})
PX4_MISSION_FRAME_COMMANDS = frozenset({20, 80, 93, 112, 114, 177, 178, 179, 187, 189, 197, 198, 200,
                                        201, 203, 204, 205, 206, 211, 212, 214, 260, 400, 530, 534,
                                        1000, 1001, 2000, 2001, 2500, 2501, 3000, 42600})


# ArduPilot (AP_Mission::sanity_check_params) takes NaN only in param4 of these commands.
ARDUPILOT_NAN_PARAM4 = frozenset({16, 17, 21, 22, 84})


def px4_check(item: MissionItem, firmware: Firmware, mission_type: int) -> int:
    """MAV_MISSION_RESULT for one uploaded item as PX4 judges it: the frame before the command
    (parse_mavlink_mission_item)."""
    commands = COMMANDS_BY_TYPE.get(mission_type)
    if commands is None:
        return codec.INVALID
    if item.frame not in firmware.supported_frames:
        return codec.UNSUPPORTED_FRAME
    by_frame = PX4_MISSION_FRAME_COMMANDS if item.frame == FRAME_MISSION else PX4_GLOBAL_COMMANDS
    if item.command not in commands or item.command not in by_frame:
        return codec.UNSUPPORTED
    return codec.ACCEPTED


def ardupilot_check(item: MissionItem, firmware: Firmware, mission_type: int, last_seq: int | None,
                    on_board: int) -> int:
    """MAV_MISSION_RESULT for one uploaded item as ArduPilot judges it, measured on ArduCopter
    SITL (tests/fixtures/storage/arducopter.json): NaN params first, then the command, then a
    located command's frame (MAV_FRAME_MISSION included), then a DO_JUMP's target (not 0, and
    on board or within the upload; `last_seq`: the upload's last seq, `on_board`: the items
    kept around a partial write)."""
    commands = COMMANDS_BY_TYPE.get(mission_type)
    if commands is None:
        return codec.INVALID
    for n, value in enumerate(item.params):
        nan_allowed = n == 3 and item.command in ARDUPILOT_NAN_PARAM4
        if math.isinf(value) or (math.isnan(value) and not nan_allowed):
            return mavlink.MAV_MISSION_INVALID_PARAM1 + n
    if item.command not in commands:
        return codec.UNSUPPORTED
    if codec.has_location(item.command) and item.frame not in firmware.supported_frames:
        return codec.UNSUPPORTED_FRAME
    if item.command == mavlink.MAV_CMD_DO_JUMP:
        target = firmware.stored_form(item).param1
        if target == 0 or (last_seq is not None and target > last_seq and target >= on_board):
            return codec.ERROR
    return codec.ACCEPTED
