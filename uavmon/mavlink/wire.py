"""The one place that opens pymavlink's links, so every link speaks MAVLink 2 with one dialect.

pymavlink picks its protocol version and dialect from environment variables at import
time; setting them here, before the import, keeps the ground station and the mock vehicle
on MAVLink 2 (needed for signing and MISSION_ITEM_INT extensions) with the ardupilotmega
dialect (a superset of common, which PX4 also speaks).
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MAVLINK_DIALECT", "ardupilotmega")

from pymavlink import mavutil

from uavmon.mission.dialect import mavlink

# If something imported pymavlink before this module, mavutil chose its dialect without the
# variables above (MAVLink 1, "all"); choose again so connections opened later speak MAVLink 2.
if mavutil.mavlink is not mavlink:
    mavutil.set_dialect("ardupilotmega")

__all__ = ["mavlink", "mavutil"]
