"""One MAVLink mission item, as MISSION_ITEM_INT carries it.

Latitude and longitude are ints in degrees * 1e7 (x, y), exactly as on the wire, so a
mission read back from a vehicle compares equal to the one sent; `lat_deg`/`lon_deg` give
floats for people and files. Home is not special here: the ground-station layer adds or
strips ArduPilot's seq-0 home, nothing above it knows.
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass, replace

# MAV_FRAME values used by missions.
FRAME_GLOBAL = 0  # MAV_FRAME_GLOBAL: altitude AMSL (home line of .waypoints)
FRAME_MISSION = 2  # MAV_FRAME_MISSION: for commands without a position
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11

# MAV_CMD values the planner emits or the mock understands.
CMD_NAV_WAYPOINT = 16
CMD_NAV_LOITER_UNLIM = 17
CMD_NAV_LOITER_TIME = 19
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_LAND = 21
CMD_NAV_TAKEOFF = 22
CMD_DO_JUMP = 177
CMD_DO_CHANGE_SPEED = 178
CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
CMD_NAV_RALLY_POINT = 5100


class MissionType(enum.IntEnum):
    """MAV_MISSION_TYPE."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


class LatLonE7:
    """Degrees for people and files from x/y held as the wire's int 1e7."""

    x: int
    y: int

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7


@dataclass(frozen=True)
class MissionItem(LatLonE7):
    """A mission item with wire-exact fields (MISSION_ITEM_INT)."""

    seq: int
    frame: int
    command: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0  # latitude * 1e7
    y: int = 0  # longitude * 1e7
    z: float = 0.0  # altitude, metres, in the frame's reference
    current: int = 0
    autocontinue: int = 1
    mission_type: int = MissionType.MISSION

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.param1, self.param2, self.param3, self.param4)

    def _key(self) -> tuple:
        # NaN is MAVLink's "unset" (e.g. yaw): two unset params are the same value.
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v
                     for v in (self.seq, self.frame, self.command, self.param1, self.param2,
                               self.param3, self.param4, self.x, self.y, self.z, self.current,
                               self.autocontinue, int(self.mission_type)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MissionItem):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def renumbered(self, seq: int) -> MissionItem:
        return replace(self, seq=seq)


def wire_float(value: float) -> float:
    """A float as MISSION_ITEM_INT carries it (float32), so file and wire values compare equal."""
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def encode_deg(value_deg: float) -> int:
    """Degrees to the wire's int 1e7, rounded to nearest (never truncated)."""
    return round(value_deg * 1e7)


def renumber(items: list[MissionItem], start: int = 0) -> list[MissionItem]:
    """Items with seq = start, start+1, ... in order."""
    return [item.renumbered(start + i) for i, item in enumerate(items)]
