"""Read (or set) a few named parameters on the vehicle, as a ground station does before a flight.

PARAM_REQUEST_READ by name, sent again each `resend_s` until its PARAM_VALUE comes; a name the
vehicle does not have never answers (firmware stays silent), so it is left out after
`timeout_s`. PX4 sends integers bytewise in the float (PARAM_ENCODE_BYTEWISE), ArduPilot
casts them (PARAM_ENCODE_C_CAST): the caller says which. A PARAM_SET is answered by the
PARAM_VALUE the vehicle then holds (sent again until it comes): that value is what counts.
"""

from __future__ import annotations

import struct
import threading
import time
from collections.abc import Sequence

from uavmon.mavlink.link import Link
from uavmon.mavlink.wire import mavlink

INT_TYPES = (mavlink.MAV_PARAM_TYPE_INT8, mavlink.MAV_PARAM_TYPE_INT16, mavlink.MAV_PARAM_TYPE_INT32,
             mavlink.MAV_PARAM_TYPE_UINT8, mavlink.MAV_PARAM_TYPE_UINT16, mavlink.MAV_PARAM_TYPE_UINT32)


def decoded(value: float, param_type: int, bytewise: bool) -> float:
    """A PARAM_VALUE's number: an integer PX4 packed into the float's bytes, else the float."""
    if bytewise and param_type in INT_TYPES:
        return float(struct.unpack("<i", struct.pack("<f", value))[0])
    return float(value)


def read_params(link: Link, names: Sequence[str], bytewise: bool, timeout_s: float = 5.0,
                resend_s: float = 1.0) -> dict[str, float]:
    """The values of `names` the vehicle answered within `timeout_s` wall seconds."""
    vehicle = link.vehicle
    if vehicle is None:
        return {}

    def request(name: str):
        return link.mav.param_request_read_encode(vehicle.sysid, vehicle.compid, name.encode(), -1)

    return _exchange(link, names, request, bytewise, timeout_s, resend_s)


def write_params(link: Link, values: dict[str, tuple[float, int]], bytewise: bool, timeout_s: float = 5.0,
                 resend_s: float = 1.0) -> dict[str, float]:
    """Set each name to its (value, MAV_PARAM_TYPE); returns what the vehicle confirmed
    (its PARAM_VALUE after the set) within `timeout_s` wall seconds, names left out if none."""
    vehicle = link.vehicle
    if vehicle is None:
        return {}

    def setting(name: str):
        value, param_type = values[name]
        sent = struct.unpack("<f", struct.pack("<i", int(value)))[0] if bytewise and param_type in INT_TYPES \
            else float(value)
        return link.mav.param_set_encode(vehicle.sysid, vehicle.compid, name.encode(), sent, param_type)

    return _exchange(link, list(values), setting, bytewise, timeout_s, resend_s)


def _exchange(link: Link, names: Sequence[str], message_for, bytewise: bool, timeout_s: float,
              resend_s: float) -> dict[str, float]:
    """Send `message_for(name)` for each name not answered yet, every `resend_s`, until each
    has its PARAM_VALUE or `timeout_s` passes."""
    wanted = set(names)
    got: dict[str, float] = {}
    done = threading.Event()

    def on_value(msg) -> None:
        name = msg.param_id.rstrip("\x00") if isinstance(msg.param_id, str) else msg.param_id.decode()
        if name in wanted and name not in got:
            got[name] = decoded(msg.param_value, msg.param_type, bytewise)
            if len(got) == len(wanted):
                done.set()

    link.add_listener(on_value, types=("PARAM_VALUE",))
    try:
        end = time.monotonic() + timeout_s
        while not done.is_set() and time.monotonic() < end:
            for name in sorted(wanted - set(got)):
                link.send(message_for(name))
            done.wait(min(resend_s, max(end - time.monotonic(), 0.0)))
    finally:
        link.remove_listener(on_value)
    return dict(got)
