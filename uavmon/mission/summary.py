"""A mission for people: one row per item and a summary (count, path length, bounding box,
time at cruise speed), as `uavmon mission show` prints it and `--json` returns it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from uavmon.geo.geodesic import path_length_m
from uavmon.mission.gis import path_coordinates
from uavmon.mission.items import CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_UNLIM, CMD_NAV_WAYPOINT, MissionItem
from uavmon.mission.mission import GLOBAL_FRAMES, Mission, command_name, frame_name, has_position

HEADERS = ("seq", "command", "frame", "lat", "lon", "alt", "hold s", "radius m")
VISITS = (CMD_NAV_WAYPOINT, CMD_NAV_LOITER_TIME)  # a hover at a waypoint, or a fixed-wing's loiter


def _number(value: float, digits: int) -> str:
    return "nan" if math.isnan(value) else f"{value:.{digits}f}"


def item_row(item: MissionItem) -> tuple[str, ...]:
    """The table row of one item; hold/radius only where the command has them."""
    positioned = item.frame in GLOBAL_FRAMES
    waypoint = item.command == CMD_NAV_WAYPOINT
    loiter = item.command == CMD_NAV_LOITER_TIME
    return (
        str(item.seq), command_name(item.command), frame_name(item.frame),
        f"{item.lat_deg:.7f}" if positioned else "-", f"{item.lon_deg:.7f}" if positioned else "-",
        _number(item.z, 1) if positioned else "-",
        _number(item.param1, 1) if waypoint or loiter else "-",
        _number(item.param3, 1) if loiter else
        _number(item.param2, 1) if waypoint or item.command == CMD_NAV_LOITER_UNLIM else "-",
    )


@dataclass(frozen=True)
class MissionSummary:
    items: int
    waypoints: int
    path_m: float
    hold_s: float
    bbox: tuple[float, float, float, float] | None  # lat_min, lon_min, lat_max, lon_max
    cruise_speed_mps: float | None

    @property
    def flight_s(self) -> float | None:
        """Time along the path at cruise speed plus the holds (None without a speed)."""
        if not self.cruise_speed_mps:
            return None
        return self.path_m / self.cruise_speed_mps + self.hold_s


def summarise(mission: Mission) -> MissionSummary:
    path = path_coordinates(mission)
    lons = [p[0] for p in path]
    lats = [p[1] for p in path]
    holds = [i.param1 for i in mission.items if i.command in VISITS and math.isfinite(i.param1)]
    bbox = (min(lats), min(lons), max(lats), max(lons)) if path else None
    return MissionSummary(
        items=len(mission.items),
        waypoints=sum(1 for i in mission.items if i.command in VISITS),
        path_m=path_length_m(lats, lons),
        hold_s=float(sum(holds)),
        bbox=bbox,
        cruise_speed_mps=mission.cruise_speed_mps or mission.speed_item_mps(),
    )


def _duration(seconds: float) -> str:
    minutes = round(seconds / 60)
    return f"{minutes // 60} h {minutes % 60:02d} min"


def summary_lines(mission: Mission, summary: MissionSummary) -> list[str]:
    lines = [f"{summary.items} items ({summary.waypoints} waypoints); "
             f"path {summary.path_m / 1000:.2f} km over the ground, from home"]
    if summary.flight_s is not None:
        lines.append(f"time: about {_duration(summary.flight_s)} at {summary.cruise_speed_mps:.1f} m/s "
                     f"(holds included: {summary.hold_s / 60:.1f} min)")
    if summary.bbox:
        s, w, n, e = summary.bbox
        lines.append(f"bounding box: lat {s:.7f} .. {n:.7f}, lon {w:.7f} .. {e:.7f}")
    home = mission.home
    if home is None:
        lines.append("home: none in this file (the vehicle's own home is used)")
    else:
        alt = ("AMSL unknown (files record it as 0, as Mission Planner does)"
               if home.alt_amsl_m is None else f"{home.alt_amsl_m:.1f} m AMSL")
        lines.append(f"home: {home.lat_deg:.7f}, {home.lon_deg:.7f}; altitude {alt}")
    if mission.fence:
        lines.append(f"geofence: inclusion polygon of {len(mission.fence)} vertices")
    if mission.firmware:
        lines.append(f"firmware: {mission.firmware}")
    return lines


def format_table(mission: Mission) -> str:
    rows = [HEADERS, *(item_row(i) for i in mission.items)]
    widths = [max(len(r[k]) for r in rows) for k in range(len(HEADERS))]
    right = {0, 3, 4, 5, 6, 7}

    def line(row: tuple[str, ...]) -> str:
        pairs = enumerate(zip(row, widths, strict=True))
        cells = [c.rjust(w) if k in right else c.ljust(w) for k, (c, w) in pairs]
        return "  ".join(cells).rstrip()

    return "\n".join(line(r) for r in rows)


def summary_json(mission: Mission) -> dict[str, Any]:
    """Items and summary as plain JSON values (NaN as null)."""
    def clean(v: float) -> float | None:
        return None if isinstance(v, float) and math.isnan(v) else v

    s = summarise(mission)
    return {
        "items": [{"seq": i.seq, "command": i.command, "command_name": command_name(i.command),
                   "frame": i.frame, "param1": clean(i.param1), "param2": clean(i.param2),
                   "param3": clean(i.param3), "param4": clean(i.param4), "x": i.x, "y": i.y,
                   "z": clean(i.z), "lat": i.lat_deg if has_position(i) else None,
                   "lon": i.lon_deg if has_position(i) else None, "current": i.current,
                   "autocontinue": i.autocontinue} for i in mission.items],
        "summary": {"items": s.items, "waypoints": s.waypoints, "path_m": s.path_m, "hold_s": s.hold_s,
                    "flight_s": s.flight_s, "bbox": list(s.bbox) if s.bbox else None},
        "home": None if mission.home is None else {"lat": mission.home.lat_deg, "lon": mission.home.lon_deg,
                                                   "alt_amsl_m": mission.home.alt_amsl_m},
        "fence_vertices": len(mission.fence),
        "cruise_speed_mps": mission.cruise_speed_mps,
        "firmware": mission.firmware,
    }
