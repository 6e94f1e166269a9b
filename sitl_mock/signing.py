"""MAVLink 2 signing on the vehicle side: keys, codecs, and which unsigned messages pass.

Each peer's codec verifies signatures itself (pymavlink); the vehicle then asks
`is_authorised` before acting on a message. With a key, only read-only traffic is tolerated
unsigned (a GCS without the key still sees the vehicle and may read its mission); every
command, mode change and mission/parameter write needs a valid signature. The key itself is
never printed, logged or returned; it is read by `uavmon.mavlink.signing`, as the ground
station reads it (hex on the command line, or a key file).
"""

from __future__ import annotations

import time

from uavmon.mavlink.wire import mavlink

SIGNING_EPOCH = 1420070400  # signing timestamps count 10 us units since 2015-01-01

# Messages a signing vehicle still accepts unsigned: nothing here changes the vehicle.
# (Unsigned heartbeats are seen, but do not keep the GCS-loss failsafe at bay.)
UNSIGNED_TOLERATED = frozenset({
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    mavlink.MAVLINK_MSG_ID_RADIO_STATUS,
    mavlink.MAVLINK_MSG_ID_REQUEST_DATA_STREAM,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
    mavlink.MAVLINK_MSG_ID_MISSION_ACK,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST,
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
})


def signing_timestamp_now() -> int:
    return int((max(time.time(), SIGNING_EPOCH) - SIGNING_EPOCH) * 100_000)


def make_codec(sysid: int, compid: int, key: bytes | None, link_id: int) -> mavlink.MAVLink:
    """A codec for one peer: tolerant parsing, and with a key, signed output."""
    codec = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    codec.robust_parsing = True
    if key is not None:
        codec.signing.secret_key = key
        codec.signing.sign_outgoing = True
        codec.signing.link_id = link_id & 0xFF
        codec.signing.timestamp = signing_timestamp_now()
        # Let every frame through the parser; the vehicle decides with `is_authorised`, so it
        # can answer a rejected command with a STATUSTEXT instead of silence.
        codec.signing.allow_unsigned_callback = lambda _mav, _msgid: True
    return codec


def was_signed_attempt(msg: mavlink.MAVLink_message) -> bool:
    """True when the frame carried a signature at all (valid or not)."""
    header = getattr(msg, "_header", None)
    return bool(header is not None and header.incompat_flags & mavlink.MAVLINK_IFLAG_SIGNED)


def is_authorised(codec: mavlink.MAVLink, msg: mavlink.MAVLink_message) -> bool:
    """May the vehicle act on `msg`? Always without a key; with one, signed or read-only."""
    if codec.signing.secret_key is None:
        return True
    return bool(msg.get_signed()) or msg.get_msgId() in UNSIGNED_TOLERATED
