"""A fixed wing's holds as its tlog shows them: where it circled each NAV_LOITER_TIME.

A hold is a stretch of the flight in AUTO with the vehicle's MISSION_CURRENT on a
NAV_LOITER_TIME item, from the first GLOBAL_POSITION_INT within `range_m` of the item's
point (before that it is still on its way) until the vehicle moves on or leaves AUTO. For
each: how far from the point it flew at most, and how far round it the bearing from the
point turned. The items are the MISSION_ITEM_INTs in the log (the ground station's writes
and the vehicle's read-back), the latest for each seq.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from pymavlink import mavutil

from uavmon.geo.frame import LocalFrame

LOITER_TIME = 19
ARDUPLANE_AUTO = 10


@dataclass
class Hold:
    seq: int
    lat_deg: float
    lon_deg: float
    t0_s: float  # vehicle time (time_boot_ms / 1000) of the first sample within range
    t1_s: float
    max_m: float  # the farthest from the point
    swept_deg: float  # how far the bearing from the point turned, summed

    @property
    def duration_s(self) -> float:
        return self.t1_s - self.t0_s


def holds_in(tlog: Path, range_m: float, vehicle_sysid: int = 1) -> list[Hold]:
    """Every hold of the flight in `tlog` (see the module docstring)."""
    log = mavutil.mavlink_connection(str(tlog))
    items: dict[int, tuple[int, float, float]] = {}
    current: int | None = None
    auto = False
    holds: list[Hold] = []
    open_hold: Hold | None = None
    last_bearing: float | None = None
    while True:
        msg = log.recv_match(type=["MISSION_ITEM_INT", "MISSION_CURRENT", "HEARTBEAT", "GLOBAL_POSITION_INT"])
        if msg is None:
            break
        kind = msg.get_type()
        if kind == "MISSION_ITEM_INT":
            items[msg.seq] = (msg.command, msg.x / 1e7, msg.y / 1e7)
            continue
        if msg.get_srcSystem() != vehicle_sysid:
            continue
        if kind == "HEARTBEAT" and msg.type != mavutil.mavlink.MAV_TYPE_GCS:
            auto = msg.custom_mode == ARDUPLANE_AUTO
        elif kind == "MISSION_CURRENT":
            current = msg.seq
        if kind in ("HEARTBEAT", "MISSION_CURRENT") and open_hold is not None \
                and (not auto or current != open_hold.seq):
            holds.append(open_hold)
            open_hold, last_bearing = None, None
        if kind != "GLOBAL_POSITION_INT" or not auto or current not in items:
            continue
        command, lat, lon = items[current]
        if command != LOITER_TIME:
            continue
        east, north = LocalFrame(lat, lon).to_en(msg.lat / 1e7, msg.lon / 1e7)
        distance = math.hypot(float(east), float(north))
        t = msg.time_boot_ms / 1000.0
        if open_hold is None:
            if distance > range_m:
                continue  # still on its way
            open_hold = Hold(current, lat, lon, t, t, 0.0, 0.0)
        bearing = math.degrees(math.atan2(float(east), float(north)))
        if last_bearing is not None:
            open_hold.swept_deg += abs(math.remainder(bearing - last_bearing, 360.0))
        last_bearing = bearing
        open_hold.t1_s = t
        open_hold.max_m = max(open_hold.max_m, distance)
    if open_hold is not None:
        holds.append(open_hold)
    return holds
