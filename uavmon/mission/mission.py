"""A mission as files carry it: flight items, home, and what surrounds them.

`items` are the flight items only, numbered from 0 (PX4's view). Home is kept apart: a
`.waypoints` file writes it as line 0 and a `.plan` as `plannedHomePosition`; the
ground-station layer adds or strips ArduPilot's seq-0 home when it talks to a vehicle.
The fence is the inclusion polygon around the network area; `cells` are the grid's cell
outlines for GIS files. Formats that cannot hold some part leave it empty, and
`uavmon.mission.files.lost_parts` names what a conversion drops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from uavmon.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    CMD_NAV_LAND,
    CMD_NAV_LOITER_UNLIM,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    FRAME_GLOBAL_TERRAIN_ALT,
    FRAME_GLOBAL_TERRAIN_ALT_INT,
    FRAME_MISSION,
    LatLonE7,
    MissionItem,
    MissionType,
    encode_deg,
    wire_float,
)

# Frames whose x/y are latitude/longitude, and the altitude reference each one uses.
GLOBAL_FRAMES: dict[int, str] = {
    FRAME_GLOBAL: "AMSL",
    FRAME_GLOBAL_INT: "AMSL",
    FRAME_GLOBAL_RELATIVE_ALT: "relative",
    FRAME_GLOBAL_RELATIVE_ALT_INT: "relative",
    FRAME_GLOBAL_TERRAIN_ALT: "terrain",
    FRAME_GLOBAL_TERRAIN_ALT_INT: "terrain",
}
KNOWN_FRAMES: frozenset[int] = frozenset({*GLOBAL_FRAMES, FRAME_MISSION})

FRAME_NAMES: dict[int, str] = {
    FRAME_GLOBAL: "GLOBAL",
    FRAME_MISSION: "MISSION",
    FRAME_GLOBAL_RELATIVE_ALT: "GLOBAL_RELATIVE_ALT",
    FRAME_GLOBAL_INT: "GLOBAL_INT",
    FRAME_GLOBAL_RELATIVE_ALT_INT: "GLOBAL_RELATIVE_ALT_INT",
    FRAME_GLOBAL_TERRAIN_ALT: "GLOBAL_TERRAIN_ALT",
    FRAME_GLOBAL_TERRAIN_ALT_INT: "GLOBAL_TERRAIN_ALT_INT",
}

# NAV commands that fly to their x/y/z (a position the safety checks must look at).
POSITIONED_COMMANDS: frozenset[int] = frozenset(
    {CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, 18, 19, CMD_NAV_LAND, CMD_NAV_TAKEOFF, 31, 82}
)


def has_position(item: MissionItem) -> bool:
    """True when the item's x/y are a latitude/longitude the vehicle will fly to."""
    return item.command in POSITIONED_COMMANDS and item.frame in GLOBAL_FRAMES


def command_name(command: int) -> str:
    """MAV_CMD name without the prefix (e.g. NAV_WAYPOINT), or the number if unknown."""
    from uavmon.mission.dialect import mavlink

    entry = mavlink.enums.get("MAV_CMD", {}).get(command)
    if entry is None or not entry.name:
        return str(command)
    return entry.name.removeprefix("MAV_CMD_")


def frame_name(frame: int) -> str:
    return FRAME_NAMES.get(frame, str(frame))


@dataclass(frozen=True)
class Home(LatLonE7):
    """Launch/return point; `alt_amsl_m` is None when no file or option said it."""

    x: int  # latitude * 1e7
    y: int  # longitude * 1e7
    alt_amsl_m: float | None = None

    @classmethod
    def from_deg(cls, lat: float, lon: float, alt_amsl_m: float | None = None) -> Home:
        return cls(encode_deg(lat), encode_deg(lon), None if alt_amsl_m is None else wire_float(alt_amsl_m))

    @property
    def alt_or_zero(self) -> float:
        """What formats with a mandatory altitude write (0 = unknown, as Mission Planner does)."""
        return 0.0 if self.alt_amsl_m is None else self.alt_amsl_m


@dataclass(frozen=True)
class CellOutline:
    """One grid cell for GIS files: its index, row, column and (lat, lon) ring."""

    cell: int
    row: int
    col: int
    ring: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Mission:
    """Flight items plus home, fence, speeds and grid outlines (all but items optional)."""

    items: tuple[MissionItem, ...]
    home: Home | None = None
    fence: tuple[tuple[int, int], ...] = ()  # inclusion polygon vertices, (lat, lon) * 1e7
    cruise_speed_mps: float | None = None
    hover_speed_mps: float | None = None
    firmware: str | None = None  # "ardupilot" | "px4" | None
    cells: tuple[CellOutline, ...] = field(default=(), compare=False)

    def speed_item_mps(self) -> float | None:
        """The speed of the first DO_CHANGE_SPEED item (param2), if any sets one."""
        for item in self.items:
            if item.command == CMD_DO_CHANGE_SPEED and math.isfinite(item.param2) and item.param2 > 0:
                return item.param2
        return None

    def positioned(self) -> list[MissionItem]:
        return [item for item in self.items if has_position(item)]

    def fence_items(self) -> list[MissionItem]:
        """The fence as MAVLink FENCE items (NAV_FENCE_POLYGON_VERTEX_INCLUSION, param1 = count)."""
        n = len(self.fence)
        return [
            MissionItem(seq=i, frame=FRAME_GLOBAL, command=CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                        param1=float(n), x=lat, y=lon, autocontinue=0, mission_type=MissionType.FENCE)
            for i, (lat, lon) in enumerate(self.fence)
        ]

