"""What GeoJSON and KML files hold of a mission, independent of either syntax.

Both formats carry the same features: home (a point), one feature per mission item (a point
at its position for global frames, no geometry otherwise) whose properties are every
MISSION_ITEM_INT field, the flight path (a line), the geofence and the grid cells
(polygons). Writers take their content from here and readers give their fields back through
`FieldSource`, so the two formats cannot drift apart and both round-trip exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

from uavmon.errors import BadInput
from uavmon.mission.items import CMD_NAV_RETURN_TO_LAUNCH, MissionItem
from uavmon.mission.mission import (
    GLOBAL_FRAMES,
    KNOWN_FRAMES,
    CellOutline,
    Home,
    Mission,
    command_name,
    frame_name,
    has_position,
)
from uavmon.mission.numbers import json_wire_float

GENERATOR = "uavmon"
INT32 = (-(2**31), 2**31 - 1)
ITEM_PARAMS = ("param1", "param2", "param3", "param4")
SPEED_KEYS = ("cruise_speed_mps", "hover_speed_mps")

Number = float | int | None
LonLatAlt = tuple[float, float, float]
ErrorAt = Callable[[str], BadInput]  # makes an error located at one feature


# -- writing ------------------------------------------------------------------------------
def item_position(item: MissionItem) -> LonLatAlt | None:
    """(lon, lat, alt) of an item in a global frame (x/y are degrees), else None."""
    if item.frame not in GLOBAL_FRAMES:
        return None
    return (item.lon_deg, item.lat_deg, json_wire_float(item.z))


def item_properties(item: MissionItem) -> dict[str, Number | str]:
    """Every field of the item, plus readable names; x/y/z only when there is no point."""
    props: dict[str, Number | str] = {
        "kind": "item",
        "seq": item.seq,
        "command": item.command,
        "command_name": command_name(item.command),
        "frame": item.frame,
        "frame_name": frame_name(item.frame),
    }
    props.update({name: json_wire_float(value) for name, value in zip(ITEM_PARAMS, item.params, strict=True)})
    if item.frame in GLOBAL_FRAMES:
        props["altitude_reference"] = GLOBAL_FRAMES[item.frame]
    else:
        props.update({"x": item.x, "y": item.y, "z": json_wire_float(item.z)})
    props.update({"current": item.current, "autocontinue": item.autocontinue})
    return props


def mission_properties(mission: Mission) -> dict[str, Number | str]:
    """Mission-level values: generator, firmware and speeds (None where unknown)."""
    def speed(value: float | None) -> Number:
        return None if value is None else json_wire_float(value)

    return {"generator": GENERATOR, "firmware": mission.firmware,
            "cruise_speed_mps": speed(mission.cruise_speed_mps),
            "hover_speed_mps": speed(mission.hover_speed_mps)}


def home_properties(home: Home) -> dict[str, Number | str]:
    alt = None if home.alt_amsl_m is None else json_wire_float(home.alt_amsl_m)
    return {"kind": "home", "alt_amsl_m": alt}


def path_coordinates(mission: Mission) -> list[LonLatAlt]:
    """The flown path for display: home, every positioned item, and home again after RTL."""
    points: list[LonLatAlt] = []
    home = (mission.home.lon_deg, mission.home.lat_deg, 0.0) if mission.home else None
    if home:
        points.append(home)
    for item in mission.items:
        if has_position(item):
            points.append(item_position(item))
        elif item.command == CMD_NAV_RETURN_TO_LAUNCH and home:
            points.append(home)
    return points


def closed_ring(ring: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
    """(lon, lat) ring from (lat, lon) vertices, first vertex repeated at the end."""
    out = [(lon, lat) for lat, lon in ring]
    return [*out, out[0]]


def fence_ring(mission: Mission) -> list[tuple[float, float]]:
    return closed_ring([(lat / 1e7, lon / 1e7) for lat, lon in mission.fence])


def cell_properties(cell: CellOutline) -> dict[str, Number | str]:
    return {"kind": "cell", "cell": cell.cell, "row": cell.row, "col": cell.col}


# -- reading ------------------------------------------------------------------------------
class FieldSource(Protocol):
    """One feature's properties, read with the format's own error locations."""

    def has(self, name: str) -> bool: ...
    def integer(self, name: str, low: int, high: int) -> int: ...
    def param(self, name: str) -> float: ...
    def text(self, name: str) -> str | None: ...
    def error(self, message: str) -> BadInput: ...


def item_from_fields(src: FieldSource, position: tuple[int, int, float] | None) -> MissionItem:
    """A MissionItem from a feature's fields and its point (x, y, z), checked."""
    seq = src.integer("seq", 0, 65535)
    frame = src.integer("frame", 0, 255)
    if frame not in KNOWN_FRAMES:
        known = ", ".join(f"{f} ({frame_name(f)})" for f in sorted(KNOWN_FRAMES))
        raise src.error(f"item {seq}: unknown MAV_FRAME {frame} (known: {known})")
    command = src.integer("command", 0, 65535)
    params = [src.param(name) for name in ITEM_PARAMS]
    if frame in GLOBAL_FRAMES:
        if position is None:
            raise src.error(f"item {seq}: frame {frame_name(frame)} needs a point geometry (its position)")
        x, y, z = position
        if math.isnan(z):
            raise src.error(f"item {seq}: the point has no altitude")
    else:
        x, y = src.integer("x", *INT32), src.integer("y", *INT32)
        z = src.param("z")
    return MissionItem(seq=seq, frame=frame, command=command, param1=params[0], param2=params[1],
                       param3=params[2], param4=params[3], x=x, y=y, z=z,
                       current=src.integer("current", 0, 1), autocontinue=src.integer("autocontinue", 0, 1))


def ordered_items(found: list[tuple[MissionItem, ErrorAt]], path: object) -> tuple[MissionItem, ...]:
    """Items sorted by seq, which must run 0, 1, 2, ... with no gap or duplicate."""
    if not found:
        raise BadInput(f"{path}: no mission items (features with kind 'item'); a bare path line does not "
                       "say the commands, frames and params of a mission, so none is invented")
    found = sorted(found, key=lambda pair: pair[0].seq)
    for expected, (item, error) in enumerate(found):
        if item.seq != expected:
            kind = "duplicate" if item.seq < expected else "gap"
            raise error(f"item seq: expected {expected}, got {item.seq} ({kind})")
    return tuple(item for item, _ in found)


def firmware_from(text: str | None, error: ErrorAt) -> str | None:
    if text in (None, "", "ardupilot", "px4"):
        return text or None
    raise error(f"firmware: expected 'ardupilot' or 'px4', got {text!r}")
