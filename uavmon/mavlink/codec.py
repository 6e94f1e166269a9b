"""The one mission-item codec, used by the ground station and by the mock vehicle alike.

A `MissionItem` holds what MISSION_ITEM_INT carries: lat/lon as int degrees * 1e7. Both
messages decode the same way: MISSION_ITEM_INT exactly, legacy MISSION_ITEM (float degrees)
rounded to the nearest 1e-7 degree, but only where x/y are a location; for a command
without one (DO_JUMP, DO_CHANGE_SPEED, ...) x/y are plain numbers in either message.
Which commands have a location follows the firmware (AP_Mission's `stored_in_location`,
plus the fence and rally points), so a legacy item round-trips as the vehicle sees it.

Also here: the `_INT` frames' plain twins (the frames mean the same, only the message that
carries them differs) and the MAV_MISSION_RESULT codes, taken from pymavlink's enums.
"""

from __future__ import annotations

from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem

Message = mavlink.MAVLink_message

# MAV_MISSION_RESULT, by pymavlink's names.
ACCEPTED = mavlink.MAV_MISSION_ACCEPTED
ERROR = mavlink.MAV_MISSION_ERROR
UNSUPPORTED_FRAME = mavlink.MAV_MISSION_UNSUPPORTED_FRAME
UNSUPPORTED = mavlink.MAV_MISSION_UNSUPPORTED
NO_SPACE = mavlink.MAV_MISSION_NO_SPACE
INVALID = mavlink.MAV_MISSION_INVALID
INVALID_SEQUENCE = mavlink.MAV_MISSION_INVALID_SEQUENCE
DENIED = mavlink.MAV_MISSION_DENIED
OPERATION_CANCELLED = mavlink.MAV_MISSION_OPERATION_CANCELLED

# Frames whose name ends in _INT mean the same as their plain twin.
PLAIN_FRAME = {
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}

# Commands whose x/y/z are a location (latitude, longitude, altitude).
POSITIONAL = frozenset({
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
    mavlink.MAV_CMD_NAV_LOITER_TURNS, mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND,
    mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT,
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT, mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT,
    mavlink.MAV_CMD_NAV_GUIDED_ENABLE, mavlink.MAV_CMD_DO_SET_HOME,
    mavlink.MAV_CMD_DO_RETURN_PATH_START, mavlink.MAV_CMD_DO_LAND_START,
    mavlink.MAV_CMD_DO_GO_AROUND, mavlink.MAV_CMD_DO_SET_ROI_LOCATION, mavlink.MAV_CMD_DO_SET_ROI,
    mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_LAND,
    mavlink.MAV_CMD_NAV_PAYLOAD_PLACE,
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, mavlink.MAV_CMD_NAV_RALLY_POINT,
})


def plain_frame(frame: int) -> int:
    """The frame without its _INT suffix (MAV_FRAME_GLOBAL_RELATIVE_ALT_INT -> ..._ALT)."""
    return PLAIN_FRAME.get(frame, frame)


def has_location(command: int) -> bool:
    """True if the command's x/y are latitude/longitude (else plain numbers)."""
    return command in POSITIONAL


def result_name(code: int) -> str:
    """MAV_MISSION_RESULT by name, e.g. 'MAV_MISSION_NO_SPACE'."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {code}"


def item_from_message(msg: Message) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT (exact) or legacy MISSION_ITEM (float degrees)."""
    legacy = msg.get_msgId() == mavlink.MAVLINK_MSG_ID_MISSION_ITEM
    if legacy and has_location(msg.command):
        x, y = round(msg.x * 1e7), round(msg.y * 1e7)
    else:
        x, y = round(msg.x), round(msg.y)
    return MissionItem(seq=msg.seq, frame=msg.frame, command=msg.command, param1=msg.param1,
                       param2=msg.param2, param3=msg.param3, param4=msg.param4, x=x, y=y,
                       z=msg.z, current=msg.current, autocontinue=msg.autocontinue,
                       mission_type=getattr(msg, "mission_type", 0))


def item_message(item: MissionItem, target_system: int, target_component: int, *,
                 legacy: bool = False, current: int | None = None) -> Message:
    """MISSION_ITEM_INT for `item` (or legacy MISSION_ITEM, degrees as floats).

    `current` overrides the item's own flag (a vehicle fills it in when it sends)."""
    flag = item.current if current is None else current
    if not legacy:
        return mavlink.MAVLink_mission_item_int_message(
            target_system, target_component, item.seq, item.frame, item.command, flag,
            item.autocontinue, item.param1, item.param2, item.param3, item.param4, item.x,
            item.y, item.z, item.mission_type)
    scale = 1e-7 if has_location(item.command) else 1.0
    return mavlink.MAVLink_mission_item_message(
        target_system, target_component, item.seq, item.frame, item.command, flag,
        item.autocontinue, item.param1, item.param2, item.param3, item.param4, item.x * scale,
        item.y * scale, item.z, item.mission_type)
