"""The MAVLink vocabulary a mission is written in: pymavlink's ardupilotmega dialect, MAVLink 2.

A mission item is MAVLink's MISSION_ITEM_INT, so its commands and frames (`MAV_CMD`, `MAV_FRAME`)
are the dialect's enums; the mission files need their names without opening a link. This module
gives the dialect only: the link's choice of protocol version lives above, in
`uavmon.mavlink.wire`, which takes its dialect from here so both speak the same one.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = ["mavlink"]
