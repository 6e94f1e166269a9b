"""The few mission items the loop flies with, all at the flight altitude above home.

Takeoff where the vehicle stands, the cruise speed, and one waypoint per visit at its cell's
centre (param1 the hold in seconds, param2 the acceptance radius, yaw left to the autopilot),
in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT as every mission uavmon writes. A vehicle that holds by
circling (a fixed wing, `Flavour.holds_by_circling`) gets a NAV_LOITER_TIME at the centre
instead of a waypoint with a hold: the same seconds, flown round the cell's centre, and
before it an `entry`: a waypoint on the circle's tangent (`uavmon.fly.loiter_entry`), whose
acceptance radius is ENTRY_ACCEPT_M, so that ArduPlane flies to the point itself rather than
turning for the loiter up to WP_RADIUS early.

Each item is sent as the target firmware stores it (`uavmon.mavlink.storage.stored_form`):
what a vehicle does not keep is not sent as if it mattered. On ArduCopter a waypoint carries
its hold only (the firmware has no per-item radius: WPNAV_RADIUS decides, so the radius is
uavmon's own arrival test alone) and yaw 0 where NaN would be dropped anyway; on PX4 and a
generic vehicle the items are as MAVLink defines them. So what uavmon holds of the mission
is, field for field, what the vehicle reports back. NAV_TAKEOFF's param2 is "empty" in
MAVLink for every flavour: the acceptance radius never goes there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uavmon.fly.loiter_entry import tangent_entry
from uavmon.geo.network import NetworkArea
from uavmon.mavlink.storage import StorageKind, stored_form
from uavmon.mavlink.wire import mavlink
from uavmon.mission.builder import change_speed_item, positioned_item
from uavmon.mission.items import (
    CMD_NAV_LAND,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    MissionItem,
)

ENTRY_ACCEPT_M = 1.0  # ArduPlane keeps whole metres; 0 would mean its own turn anticipation


@dataclass(frozen=True)
class FlightItems:
    area: NetworkArea
    alt_m: float
    accept_radius_m: float
    storage: StorageKind = StorageKind.GENERIC  # the target's (`Flavour.storage_kind`)
    holds_by_circling: bool = False  # the target's (`Flavour.holds_by_circling`)

    def _at(self, command: int, lat: float, lon: float, p1: float, p2: float) -> MissionItem:
        item = positioned_item(command, FRAME_GLOBAL_RELATIVE_ALT_INT, lat, lon, self.alt_m,
                               p1=p1, p2=p2, p4=math.nan)
        return stored_form(item, self.storage)

    def takeoff(self, lat: float, lon: float) -> MissionItem:
        return self._at(CMD_NAV_TAKEOFF, lat, lon, 0.0, 0.0)

    def waypoint(self, cell: int, hold_s: float) -> MissionItem:
        lat, lon = self.area.centre_latlon(cell)
        if self.holds_by_circling and hold_s > 0:
            return self._at(mavlink.MAV_CMD_NAV_LOITER_TIME, lat, lon, hold_s, 0.0)
        return self._at(CMD_NAV_WAYPOINT, lat, lon, hold_s, self.accept_radius_m)

    def entry(self, lat: float, lon: float) -> MissionItem:
        """A waypoint flown through on the way into a loiter circle (no hold)."""
        return self._at(CMD_NAV_WAYPOINT, lat, lon, 0.0, ENTRY_ACCEPT_M)

    def visit(self, from_cell: int, cell: int, hold_s: float, circle_m: float,
              clockwise: bool) -> list[MissionItem]:
        """The items of a visit to `cell`: its waypoint, after an entry on the tangent of the
        circle (`circle_m`, flown `clockwise` or not) when it is a loiter flown into from
        another cell."""
        waypoint = self.waypoint(cell, hold_s)
        if waypoint.command != mavlink.MAV_CMD_NAV_LOITER_TIME or cell == from_cell:
            return [waypoint]
        centres = self.area.grid.centres
        point = tangent_entry(tuple(centres[from_cell]), tuple(centres[cell]), circle_m, clockwise)
        if point is None:
            return [waypoint]
        lat, lon = self.area.frame.to_latlon(*point)
        return [self.entry(float(lat), float(lon)), waypoint]

    def land(self, cell: int) -> MissionItem:
        """Fly to `cell`'s centre at the flight altitude, descend there and land (a swap)."""
        lat, lon = self.area.centre_latlon(cell)
        return self._at(CMD_NAV_LAND, lat, lon, 0.0, 0.0)

    def speed(self, mps: float) -> MissionItem:
        """The cruise speed; a fixed wing's as its airspeed (ArduPlane takes a ground speed as
        the least it keeps, "Set groundspeed", and goes on at AIRSPEED_CRUISE)."""
        return stored_form(change_speed_item(mps, airspeed=self.holds_by_circling), self.storage)
