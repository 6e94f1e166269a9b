"""The few mission items the loop flies with, all at the flight altitude above home.

Takeoff where the vehicle stands, the cruise speed, and one waypoint per visit at its cell's
centre (param1 the hold in seconds, param2 the acceptance radius, yaw left to the autopilot),
in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT as every mission uavmon writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uavmon.geo.network import NetworkArea
from uavmon.mission.builder import change_speed_item, positioned_item
from uavmon.mission.items import CMD_NAV_TAKEOFF, CMD_NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT_INT, MissionItem


@dataclass(frozen=True)
class FlightItems:
    area: NetworkArea
    alt_m: float
    accept_radius_m: float

    def _at(self, command: int, lat: float, lon: float, hold_s: float) -> MissionItem:
        return positioned_item(command, FRAME_GLOBAL_RELATIVE_ALT_INT, lat, lon, self.alt_m,
                               p1=hold_s, p2=self.accept_radius_m, p4=math.nan)

    def takeoff(self, lat: float, lon: float) -> MissionItem:
        return self._at(CMD_NAV_TAKEOFF, lat, lon, 0.0)

    def waypoint(self, cell: int, hold_s: float) -> MissionItem:
        lat, lon = self.area.centre_latlon(cell)
        return self._at(CMD_NAV_WAYPOINT, lat, lon, hold_s)

    @staticmethod
    def speed(mps: float) -> MissionItem:
        return change_speed_item(mps)
