"""Ask the vehicle for the telemetry this layer needs.

ArduPilot sends almost nothing to a new ground station until asked, and older firmware
only understands the legacy REQUEST_DATA_STREAM; newer firmware and PX4 prefer
MAV_CMD_SET_MESSAGE_INTERVAL per message. We send both to ArduPilot and the latter to
everyone, without waiting for their ACKs (a vehicle that does not know one of them just
refuses it; nothing here is worth failing a connection over). `Vehicle` re-sends them
when position reports stop while heartbeats go on (a rebooted ArduPilot forgets them).
"""

from __future__ import annotations

from uavmon.mavlink.flavour import ArduPilot, Flavour
from uavmon.mavlink.link import Link
from uavmon.mavlink.wire import mavlink

# message id -> rate as a fraction of the requested telemetry rate (1.0) or fixed Hz (< 0)
MESSAGE_RATES: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 1.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: -1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: -1.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: -1.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: -1.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: -1.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: -1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: -0.5,
}
# ArduPilot's stream groups that carry the messages above (and EKF_STATUS_REPORT).
ARDUPILOT_STREAMS = (mavlink.MAV_DATA_STREAM_EXTENDED_STATUS, mavlink.MAV_DATA_STREAM_POSITION,
                     mavlink.MAV_DATA_STREAM_EXTRA1, mavlink.MAV_DATA_STREAM_EXTRA3)


def message_rate_hz(message_id: int, rate_hz: float) -> float:
    factor = MESSAGE_RATES[message_id]
    return factor * rate_hz if factor > 0 else -factor


def request_streams(link: Link, flavour: Flavour, rate_hz: float) -> None:
    """Send the stream requests for `rate_hz` position/attitude telemetry."""
    vehicle = link.vehicle
    if vehicle is None:
        return
    mav = link.mav
    if isinstance(flavour, ArduPilot):
        for stream in ARDUPILOT_STREAMS:
            stream_rate = max(1, round(rate_hz)) if stream != mavlink.MAV_DATA_STREAM_EXTRA3 else 1
            link.send(mav.request_data_stream_encode(vehicle.sysid, vehicle.compid, stream,
                                                     stream_rate, 1))
    for message_id in MESSAGE_RATES:
        interval_us = 1e6 / message_rate_hz(message_id, rate_hz)
        link.send(mav.command_long_encode(vehicle.sysid, vehicle.compid,
                                          mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                          float(message_id), interval_us, 0, 0, 0, 0, 0))
    link.send(mav.command_long_encode(vehicle.sysid, vehicle.compid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                                      0, float(mavlink.MAVLINK_MSG_ID_HOME_POSITION), 0, 0, 0, 0, 0, 0))
