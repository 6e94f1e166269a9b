"""QGroundControl `.plan` files (JSON): mission, inclusion geofence, rally points.

Written as QGroundControl writes them (keys sorted, 4-space indent): `fileType` "Plan",
`version` 1, `groundStation` "uavmon"; `mission` version 2 with `firmwareType` (MAV_AUTOPILOT:
3 ArduPilot, 12 PX4), `vehicleType` 2 (quadrotor), `cruiseSpeed`, `hoverSpeed`,
`plannedHomePosition` [lat, lon, alt AMSL] and `SimpleItem`s whose `params` are the 7 MAVLink
params (5-7 = lat, lon, alt for global frames; NaN written as null, as QGC does);
`geoFence` version 2 with one inclusion polygon; `rallyPoints` version 2.

Frames are written as the items carry them (6 = relative altitude, INT variant, by default);
nothing is converted. The reader checks every key and type and names the line of a bad value.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

from uavmon.atomic import write_text
from uavmon.errors import BadInput
from uavmon.mission.items import MissionItem
from uavmon.mission.jsonlines import JsonReader, Path, format_path, json_type, load_json_with_lines
from uavmon.mission.mission import GLOBAL_FRAMES, KNOWN_FRAMES, Home, Mission, frame_name
from uavmon.mission.numbers import json_wire_float
from uavmon.mission.waypoints import read_text_file

FIRMWARE_TYPES: dict[str, int] = {"ardupilot": 3, "px4": 12}
GENERIC_FIRMWARE = 0  # MAV_AUTOPILOT_GENERIC, for missions made for no firmware in particular
VEHICLE_QUADROTOR = 2
# QGroundControl's defaults, written when a mission does not say its speeds.
QGC_CRUISE_SPEED = 15.0
QGC_HOVER_SPEED = 5.0


# -- writing ------------------------------------------------------------------------------
def _x_param(value: int, frame: int) -> float | int:
    """Param 5/6 of a plan item: degrees for global frames, the raw int otherwise."""
    return value / 1e7 if frame in GLOBAL_FRAMES else value


def _simple_item(item: MissionItem, jump_id: int) -> dict[str, Any]:
    return {
        "autoContinue": bool(item.autocontinue),
        "command": item.command,
        "doJumpId": jump_id,
        "frame": item.frame,
        "params": [*(json_wire_float(p) for p in item.params),
                   _x_param(item.x, item.frame), _x_param(item.y, item.frame), json_wire_float(item.z)],
        "type": "SimpleItem",
    }


def plan_document(mission: Mission) -> dict[str, Any]:
    """The `.plan` JSON object for `mission` (needs a home: QGC plans always have one)."""
    if mission.home is None:
        raise BadInput("a .plan file needs the planned home position, and this mission has none "
                       "(give one with --home LAT,LON)")
    home = mission.home
    fence = []
    if mission.fence:
        fence = [{"inclusion": True, "polygon": [[lat / 1e7, lon / 1e7] for lat, lon in mission.fence],
                  "version": 1}]
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": fence, "version": 2},
        "groundStation": "uavmon",
        "mission": {
            "cruiseSpeed": json_wire_float(mission.cruise_speed_mps or QGC_CRUISE_SPEED),
            "firmwareType": FIRMWARE_TYPES.get(mission.firmware or "", GENERIC_FIRMWARE),
            "hoverSpeed": json_wire_float(mission.hover_speed_mps or QGC_HOVER_SPEED),
            "items": [_simple_item(item, i + 1) for i, item in enumerate(mission.items)],
            "plannedHomePosition": [home.lat_deg, home.lon_deg, json_wire_float(home.alt_or_zero)],
            "vehicleType": VEHICLE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def format_plan(mission: Mission) -> str:
    return json.dumps(plan_document(mission), indent=4, sort_keys=True, allow_nan=False) + "\n"


def write_plan(path: str | os.PathLike[str], mission: Mission) -> None:
    write_text(path, format_plan(mission))


# -- reading ------------------------------------------------------------------------------
def _read_item(r: JsonReader, at: Path, seq: int) -> MissionItem:
    kind = r.get((*at, "type"), str)
    if kind != "SimpleItem":
        raise r.error((*at, "type"), f"{format_path(at)}: {kind!r} items (surveys, corridor scans, "
                                     "...) are not supported; only \"SimpleItem\"")
    frame = r.integer((*at, "frame"), 0, 255)
    if frame not in KNOWN_FRAMES:
        known = ", ".join(f"{f} ({frame_name(f)})" for f in sorted(KNOWN_FRAMES))
        raise r.error((*at, "frame"), f"{format_path(at)}.frame: unknown MAV_FRAME {frame} (known: {known})")
    command = r.integer((*at, "command"), 0, 65535)
    auto = r.get((*at, "autoContinue"), bool)
    r.get((*at, "doJumpId"), int, required=False)
    params_at = (*at, "params")
    params = r.get(params_at, list)
    if len(params) != 7:
        raise r.error(params_at, f"{format_path(params_at)}: expected 7 values, got {len(params)}")
    p = [r.param((*params_at, i)) for i in (0, 1, 2, 3)]
    if frame in GLOBAL_FRAMES:
        x = r.degrees((*params_at, 4), 90.0)
        y = r.degrees((*params_at, 5), 180.0)
    else:
        x = r.raw_int_param((*params_at, 4))
        y = r.raw_int_param((*params_at, 5))
    z = r.param((*params_at, 6))
    if math.isnan(z) and frame in GLOBAL_FRAMES:
        raise r.error((*params_at, 6), f"{format_path((*params_at, 6))}: a positioned item needs an "
                                       "altitude, got null")
    return MissionItem(seq=seq, frame=frame, command=command, param1=p[0], param2=p[1], param3=p[2],
                       param4=p[3], x=x, y=y, z=z, autocontinue=int(auto))


def _read_fence(r: JsonReader) -> tuple[tuple[int, int], ...]:
    if not isinstance(r.data.get("geoFence"), dict):
        r.get(("geoFence",), dict, required=False)
        return ()
    circles = r.get(("geoFence", "circles"), list, required=False, default=[])
    polygons = r.get(("geoFence", "polygons"), list, required=False, default=[])
    if circles:
        raise r.error(("geoFence", "circles"), "geoFence.circles: circular fences are not supported "
                                               "(uavmon keeps one inclusion polygon)")
    if len(polygons) > 1:
        raise r.error(("geoFence", "polygons", 1), f"geoFence.polygons: {len(polygons)} polygons; "
                                                   "uavmon keeps one inclusion polygon")
    if not polygons:
        return ()
    at: Path = ("geoFence", "polygons", 0)
    r.get(at, dict)
    if r.get((*at, "inclusion"), bool) is not True:
        raise r.error((*at, "inclusion"), f"{format_path(at)}: exclusion polygons are not supported")
    vertices = r.get((*at, "polygon"), list)
    if len(vertices) < 3:
        raise r.error((*at, "polygon"), f"{format_path(at)}.polygon: needs at least 3 vertices, "
                                        f"got {len(vertices)}")
    fence = []
    for i, vertex in enumerate(vertices):
        v_at = (*at, "polygon", i)
        if not isinstance(vertex, list) or len(vertex) != 2:
            raise r.error(v_at, f"{format_path(v_at)}: expected [latitude, longitude]")
        fence.append((r.degrees((*v_at, 0), 90.0), r.degrees((*v_at, 1), 180.0)))
    return tuple(fence)


def parse_plan(text: str, path: str | os.PathLike[str] = "<text>") -> Mission:
    """Parse `.plan` JSON text into a Mission."""
    data, lines = load_json_with_lines(text.lstrip("\ufeff"), path)
    r = JsonReader(data, lines, path)
    if not isinstance(data, dict):
        raise r.error((), f"expected a JSON object (a QGroundControl plan), got {json_type(data)}")
    if r.get(("fileType",), str) != "Plan":
        raise r.error(("fileType",), f"fileType: expected \"Plan\", got {data['fileType']!r}")
    if r.integer(("version",), 0, 1000) != 1:
        raise r.error(("version",), f"version: only plan file version 1 is known, got {data['version']}")
    r.get(("mission",), dict)
    if r.integer(("mission", "version"), 0, 1000) != 2:
        raise r.error(("mission", "version"), "mission.version: only mission version 2 is known, "
                                              f"got {data['mission']['version']}")
    firmware_type = r.integer(("mission", "firmwareType"), 0, 255)
    r.integer(("mission", "vehicleType"), 0, 255)
    r.get(("mission", "cruiseSpeed"), float)
    r.get(("mission", "hoverSpeed"), float)
    cruise = r.param(("mission", "cruiseSpeed"))
    hover = r.param(("mission", "hoverSpeed"))
    home_at: Path = ("mission", "plannedHomePosition")
    home_raw = r.get(home_at, list)
    if len(home_raw) != 3:
        raise r.error(home_at, "mission.plannedHomePosition: expected [lat, lon, alt], "
                               f"got {len(home_raw)} values")
    home_alt = r.param((*home_at, 2))
    home = Home(r.degrees((*home_at, 0), 90.0), r.degrees((*home_at, 1), 180.0),
                None if math.isnan(home_alt) or home_alt == 0.0 else home_alt)
    items_raw = r.get(("mission", "items"), list)
    items = []
    for i in range(len(items_raw)):
        r.get(("mission", "items", i), dict)
        items.append(_read_item(r, ("mission", "items", i), i))
    if isinstance(data.get("rallyPoints"), dict):
        points = r.get(("rallyPoints", "points"), list, required=False, default=[])
        if points:
            raise r.error(("rallyPoints", "points"), f"rallyPoints: {len(points)} rally points; uavmon "
                                                     "does not carry rally points")
    firmware = {v: k for k, v in FIRMWARE_TYPES.items()}.get(firmware_type)
    return Mission(items=tuple(items), home=home, fence=_read_fence(r), cruise_speed_mps=cruise,
                   hover_speed_mps=hover, firmware=firmware)


def read_plan(path: str | os.PathLike[str]) -> Mission:
    return parse_plan(read_text_file(path), path)
