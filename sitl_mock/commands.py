"""COMMAND_LONG / COMMAND_INT: every command gets a COMMAND_ACK, unsupported ones included.

The handlers return a MAV_RESULT; the vehicle does the work. Command ids and parameter use
follow the MAVLink common set as ArduCopter and PX4 implement them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from sitl_mock.firmware import (
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_FAILED,
    MAV_RESULT_TEMPORARILY_REJECTED,
    MAV_RESULT_UNSUPPORTED,
)
from sitl_mock.transport import Peer
from uavmon.mavlink.wire import mavlink

if TYPE_CHECKING:
    from sitl_mock.vehicle import MockVehicle

CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_LAND = 21
CMD_NAV_TAKEOFF = 22
CMD_DO_SET_MODE = 176
CMD_DO_CHANGE_SPEED = 178
CMD_DO_REPOSITION = 192
CMD_DO_PAUSE_CONTINUE = 193
CMD_DO_SET_MISSION_CURRENT = 224
CMD_MISSION_START = 300
CMD_COMPONENT_ARM_DISARM = 400
CMD_GET_HOME_POSITION = 410
CMD_GET_MESSAGE_INTERVAL = 510
CMD_SET_MESSAGE_INTERVAL = 511
CMD_REQUEST_MESSAGE = 512
CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
CMD_BATTERY_RESET = 42651
FORCE_MAGIC = 21196  # param2 of ARM_DISARM that skips the checks

Args = tuple[float, float, float, float, float, float, float]


def as_int(value: float, default: int = 0) -> int:
    """A command parameter as an integer; NaN (MAVSDK's "unused") and inf give `default`."""
    return int(value) if math.isfinite(value) else default
Handler = Callable[["MockVehicle", Peer, Args, bool], int]


def _arm(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    force = as_int(p[1]) == FORCE_MAGIC
    if math.isfinite(p[0]) and round(p[0]) == 1:
        return v.arm(force)
    return v.disarm(force)


def _set_mode(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    if not as_int(p[0]) & 1:  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        return MAV_RESULT_UNSUPPORTED
    return v.set_mode_number(v.flavour.custom_mode_of_command(as_int(p[1]), as_int(p[2])))


def _takeoff(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.takeoff_command(p[6])


def _mission_start(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.mission_start(as_int(p[0]), as_int(p[1]))


def _set_current(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.set_mission_current(as_int(p[0]))


def _rtl(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.set_mode_name(v.flavour.rtl_mode)


def _land(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    if v.flavour.land_mode is None:
        return MAV_RESULT_UNSUPPORTED  # ArduPlane lands by a mission's NAV_LAND only
    return v.set_mode_name(v.flavour.land_mode)


def _change_speed(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    if not (math.isfinite(p[1]) and p[1] > 0):
        return MAV_RESULT_ACCEPTED  # -1 or NaN: no change
    v.flight.perf.cruise = float(p[1])
    return MAV_RESULT_ACCEPTED


def _reposition(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    lat = p[4] / 1e7 if is_int else p[4]
    lon = p[5] / 1e7 if is_int else p[5]
    return v.reposition(lat, lon, p[6], p[0])


def _pause_continue(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    if as_int(p[0]) == 0:
        return v.set_mode_name(v.flavour.hold_mode)
    return v.set_mode_name(v.flavour.mission_mode)


def _home(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.request_message(peer, 242)


def _set_interval(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.set_message_interval(peer, as_int(p[0]), p[1])


def _get_interval(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    msg_id = as_int(p[0])
    hz = v.streams_for(peer).rate_hz(msg_id)
    interval_us = int(1e6 / hz) if hz > 0 else (0 if msg_id == 0 else -1)
    v.send(peer, mavlink.MAVLink_message_interval_message(msg_id, interval_us))
    return MAV_RESULT_ACCEPTED


def _request_message(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    return v.request_message(peer, as_int(p[0]))


def _battery_reset(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    """MAV_CMD_BATTERY_RESET: param1 the battery mask, param2 the percentage (sitl_mock.battery)."""
    return MAV_RESULT_ACCEPTED if v.battery.reset(as_int(p[0]), p[1]) else MAV_RESULT_FAILED


def _capabilities(v: MockVehicle, peer: Peer, p: Args, is_int: bool) -> int:
    if as_int(p[0]) != 1:
        return MAV_RESULT_ACCEPTED
    return v.request_message(peer, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)


HANDLERS: dict[int, Handler] = {
    CMD_COMPONENT_ARM_DISARM: _arm,
    CMD_DO_SET_MODE: _set_mode,
    CMD_NAV_TAKEOFF: _takeoff,
    CMD_MISSION_START: _mission_start,
    CMD_DO_SET_MISSION_CURRENT: _set_current,
    CMD_NAV_RETURN_TO_LAUNCH: _rtl,
    CMD_NAV_LAND: _land,
    CMD_DO_CHANGE_SPEED: _change_speed,
    CMD_DO_REPOSITION: _reposition,
    CMD_DO_PAUSE_CONTINUE: _pause_continue,
    CMD_GET_HOME_POSITION: _home,
    CMD_SET_MESSAGE_INTERVAL: _set_interval,
    CMD_GET_MESSAGE_INTERVAL: _get_interval,
    CMD_REQUEST_MESSAGE: _request_message,
    CMD_REQUEST_AUTOPILOT_CAPABILITIES: _capabilities,
    CMD_BATTERY_RESET: _battery_reset,
}


def handle_command(v: MockVehicle, peer: Peer, msg: mavlink.MAVLink_message) -> None:
    """Run one COMMAND_LONG or COMMAND_INT and send its COMMAND_ACK to the sender."""
    is_int = msg.get_msgId() == mavlink.MAVLINK_MSG_ID_COMMAND_INT
    if is_int:
        args: Args = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
    else:
        args = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
    handler = HANDLERS.get(msg.command)
    if handler is None:
        result = MAV_RESULT_UNSUPPORTED
    else:
        try:
            result = handler(v, peer, args, is_int)
        except (ValueError, OverflowError):  # NaN or inf where an integer was due
            result = v.flavour.bad_number_result
    v.send(peer, mavlink.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(),
                                                     msg.get_srcComponent()))
    # Messages a command asked for follow its ACK, as both firmwares order them.
    pending, v.after_ack = v.after_ack, []
    for send_later in pending:
        send_later()


__all__ = ["MAV_RESULT_TEMPORARILY_REJECTED", "handle_command"]
