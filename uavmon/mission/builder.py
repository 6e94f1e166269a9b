"""From a planner's cell sequence to a mission a vehicle can fly.

Takeoff at home (the start cell's centre), an optional DO_CHANGE_SPEED to the UAV's cruise
speed, one NAV_WAYPOINT per visit at the cell centre (param1 = hold time for collecting the
cluster head's data, param2 = acceptance radius), then the end: RTL, or an unlimited loiter
at the last cell. A planner's "stay" (the same cell twice in a row) hovers one more round, so
it becomes extra hold time on the waypoint rather than a second waypoint at the same spot.
A fixed-wing cannot hover: with `loiter_radius_m` each visit is a NAV_LOITER_TIME circle of
that radius at the cell centre (param1 its time, at least one full circle; param3 the radius)
and the speed is set as airspeed.
The result passes `check_mission` or is refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from uavmon.errors import BadInput
from uavmon.geo.network import NetworkArea
from uavmon.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_NAV_LOITER_TIME,
    CMD_NAV_LOITER_UNLIM,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    FRAME_GLOBAL_TERRAIN_ALT_INT,
    FRAME_MISSION,
    MissionItem,
    encode_deg,
    renumber,
    wire_float,
)
from uavmon.mission.limits import Limits
from uavmon.mission.mission import CellOutline, Home, Mission
from uavmon.mission.safety import check_mission
from uavmon.model.grid import START_CELL

ALTITUDE_FRAMES: dict[str, int] = {
    "relative": FRAME_GLOBAL_RELATIVE_ALT_INT,
    "terrain": FRAME_GLOBAL_TERRAIN_ALT_INT,
}
END_ACTIONS: tuple[str, ...] = ("rtl", "loiter")
FIRMWARES: tuple[str, ...] = ("ardupilot", "px4")
SPEED_TYPE_GROUND = 1.0  # DO_CHANGE_SPEED param1: ground speed (multicopters)
SPEED_TYPE_AIR = 0.0  # DO_CHANGE_SPEED param1: airspeed (fixed-wing)


@dataclass(frozen=True)
class MissionOptions:
    """How cells become items; defaults match the model (100 m, the paper's 1 km/min)."""

    alt_m: float = 100.0
    hold_s: float = 0.0
    accept_radius_m: float = 0.0  # 0: the autopilot's own (WPNAV_RADIUS / NAV_ACC_RAD)
    speed_mps: float | None = 1000.0 / 60.0
    end: str = "rtl"
    altitude_frame: str = "relative"
    yaw_deg: float = math.nan  # NaN: the autopilot's heading mode (towards the next waypoint)
    stay_s: float = 60.0  # one planner round hovering, for a "stay"
    firmware: str = "ardupilot"
    home_alt_amsl_m: float | None = None
    home_latlon: tuple[float, float] | None = None  # None: the start cell's centre
    limits: Limits = field(default_factory=Limits)
    loiter_radius_m: float | None = None  # a fixed-wing's: visits become loiter circles

    def __post_init__(self) -> None:
        checks = [
            ("--alt", self.alt_m, math.isfinite(self.alt_m) and self.alt_m > 0, "metres > 0"),
            ("--hold", self.hold_s, math.isfinite(self.hold_s) and self.hold_s >= 0, "seconds >= 0"),
            ("--accept-radius", self.accept_radius_m,
             math.isfinite(self.accept_radius_m) and self.accept_radius_m >= 0, "metres >= 0"),
            ("--speed", self.speed_mps, self.speed_mps is None or (math.isfinite(self.speed_mps)
                                                                    and self.speed_mps > 0), "m/s > 0"),
            ("--end", self.end, self.end in END_ACTIONS, " or ".join(END_ACTIONS)),
            ("--frame", self.altitude_frame, self.altitude_frame in ALTITUDE_FRAMES,
             " or ".join(ALTITUDE_FRAMES)),
            ("--firmware", self.firmware, self.firmware in FIRMWARES, " or ".join(FIRMWARES)),
            ("stay time", self.stay_s, math.isfinite(self.stay_s) and self.stay_s >= 0, "seconds >= 0"),
            ("loiter radius", self.loiter_radius_m, self.loiter_radius_m is None
             or (math.isfinite(self.loiter_radius_m) and self.loiter_radius_m > 0), "metres > 0"),
        ]
        for option, value, ok, expected in checks:
            if not ok:
                raise BadInput(f"{option}: expected {expected}, got {value!r}")

    @property
    def frame(self) -> int:
        return ALTITUDE_FRAMES[self.altitude_frame]


def _visits(cells: Sequence[int], n_cells: int, hold_s: float, stay_s: float) -> list[tuple[int, float]]:
    """(cell, hold seconds) per waypoint: consecutive repeats add a round's hover each."""
    visits: list[tuple[int, float]] = []
    for i, raw in enumerate(cells):
        cell = int(raw)
        if cell != raw or not 0 <= cell < n_cells:
            raise BadInput(f"cell sequence: entry {i} is {raw!r}, not a cell of a {n_cells}-cell grid")
        if visits and visits[-1][0] == cell:
            visits[-1] = (cell, visits[-1][1] + stay_s)
        else:
            visits.append((cell, hold_s))
    return visits


def positioned_item(command: int, frame: int, lat: float, lon: float, alt: float,
                    p1: float = 0.0, p2: float = 0.0, p3: float = 0.0, p4: float = 0.0) -> MissionItem:
    """An item at a position (degrees, altitude in `frame`), every field as the wire keeps it."""
    return MissionItem(seq=0, frame=frame, command=command, param1=wire_float(p1), param2=wire_float(p2),
                       param3=wire_float(p3), param4=wire_float(p4), x=encode_deg(lat), y=encode_deg(lon),
                       z=wire_float(alt))


def change_speed_item(speed_mps: float, airspeed: bool = False) -> MissionItem:
    """DO_CHANGE_SPEED to a ground speed (a fixed-wing's: an airspeed), throttle unchanged."""
    return MissionItem(seq=0, frame=FRAME_MISSION, command=CMD_DO_CHANGE_SPEED,
                       param1=SPEED_TYPE_AIR if airspeed else SPEED_TYPE_GROUND, param2=wire_float(speed_mps),
                       param3=-1.0)


def build_mission(cells: Sequence[int], area: NetworkArea, options: MissionOptions = MissionOptions(),
                  start: int = START_CELL) -> Mission:
    """The mission that flies `cells` in order over `area`, checked against the limits."""
    if not cells:
        raise BadInput("cell sequence: empty, nothing to fly")
    if not 0 <= start < area.grid.n_cells:
        raise BadInput(f"start cell {start} is not a cell of a {area.grid.n_cells}-cell grid")
    frame = options.frame
    home_lat, home_lon = options.home_latlon or area.home_latlon(start)
    if not area.contains_latlon(home_lat, home_lon):
        raise BadInput(f"--home: {home_lat:.7f}, {home_lon:.7f} is outside the network area")
    items = [positioned_item(CMD_NAV_TAKEOFF, frame, home_lat, home_lon, options.alt_m, p4=options.yaw_deg)]
    loiter = options.loiter_radius_m
    if options.speed_mps is not None:
        items.append(change_speed_item(options.speed_mps, airspeed=loiter is not None))
    visits = _visits(cells, area.grid.n_cells, options.hold_s, options.stay_s)
    for cell, hold in visits:
        lat, lon = area.centre_latlon(cell)
        if loiter is None:
            items.append(positioned_item(CMD_NAV_WAYPOINT, frame, lat, lon, options.alt_m,
                                         p1=hold, p2=options.accept_radius_m, p4=options.yaw_deg))
        else:
            items.append(positioned_item(CMD_NAV_LOITER_TIME, frame, lat, lon, options.alt_m,
                                         p1=max(hold, _one_circle_s(loiter, options.speed_mps)), p3=loiter))
    if options.end == "rtl":
        items.append(MissionItem(seq=0, frame=FRAME_MISSION, command=CMD_NAV_RETURN_TO_LAUNCH))
    else:
        lat, lon = area.centre_latlon(visits[-1][0])
        items.append(positioned_item(CMD_NAV_LOITER_UNLIM, frame, lat, lon, options.alt_m,
                                     p4=options.yaw_deg))
    speed = None if options.speed_mps is None else wire_float(options.speed_mps)
    mission = Mission(
        items=tuple(renumber(items)),
        home=Home.from_deg(home_lat, home_lon, options.home_alt_amsl_m),
        fence=tuple((encode_deg(a), encode_deg(b)) for a, b in area.boundary_latlon),
        cruise_speed_mps=speed,
        hover_speed_mps=speed,
        firmware=options.firmware,
        cells=grid_outlines(area),
    )
    check_mission(mission, options.limits, area)
    return mission


def _one_circle_s(radius_m: float, speed_mps: float | None) -> float:
    """Seconds of one loiter circle (at the model's speed when the vehicle keeps its own)."""
    return math.ceil(2 * math.pi * radius_m / (speed_mps or 1000.0 / 60.0))


def grid_outlines(area: NetworkArea) -> tuple[CellOutline, ...]:
    """Every cell's outline, for GIS files."""
    outlines = []
    for cell in range(area.grid.n_cells):
        row, col = area.grid.row_col(cell)
        outlines.append(CellOutline(cell, row, col, tuple(area.cell_polygon_latlon(cell))))
    return tuple(outlines)
