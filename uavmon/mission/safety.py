"""Safety checks a mission must pass before it is written or sent to a vehicle.

Every positioned item inside the network area (or, for a mission read from a file with no
grid, inside its inclusion fence), every altitude within [0, limit] above home, and no more
items than the autopilot stores. A failure is `BadInput` naming the item and the value: a
mission that breaks a limit is refused, never trimmed or clamped.
"""

from __future__ import annotations

import math

import numpy as np

from uavmon.errors import BadInput
from uavmon.geo.network import NetworkArea
from uavmon.mission.items import MissionItem
from uavmon.mission.limits import Limits
from uavmon.mission.mission import GLOBAL_FRAMES, Mission, command_name, has_position


def _label(item: MissionItem) -> str:
    return f"item {item.seq} ({command_name(item.command)})"


def _unwrap(lon: float, reference: float) -> float:
    """`lon` shifted by 360 degrees to within 180 of `reference` (for the antimeridian)."""
    return (lon - reference + 180.0) % 360.0 - 180.0 + reference


def point_in_polygon(lat: float, lon: float, ring: list[tuple[float, float]]) -> bool:
    """Even-odd rule in the lat/lon plane, as autopilots test polygon fences; longitudes are
    unwrapped around the first vertex so a fence across the antimeridian still works."""
    reference = ring[0][1]
    ring = [(a, _unwrap(b, reference)) for a, b in ring]
    lon = _unwrap(lon, reference)
    inside = False
    n = len(ring)
    for i in range(n):
        (y1, x1), (y2, x2) = ring[i], ring[(i + 1) % n]
        if (y1 > lat) != (y2 > lat):
            x_cross = x1 + (lat - y1) * (x2 - x1) / (y2 - y1)
            if lon < x_cross:
                inside = not inside
    return inside


def _check_altitude(item: MissionItem, mission: Mission, limits: Limits) -> None:
    reference = GLOBAL_FRAMES[item.frame]
    if not math.isfinite(item.z):
        raise BadInput(f"{_label(item)}: altitude {item.z} is not a number")
    above_home = item.z
    if reference == "AMSL":
        home_alt = mission.home.alt_amsl_m if mission.home else None
        if home_alt is None:
            raise BadInput(f"{_label(item)}: altitude {item.z:g} m is above sea level and the home "
                           "altitude is unknown, so the altitude limit cannot be checked")
        above_home = item.z - home_alt
    if not 0.0 <= above_home <= limits.alt_limit_m:
        raise BadInput(f"{_label(item)}: altitude {above_home:g} m above "
                       f"{'terrain' if reference == 'terrain' else 'home'} is outside "
                       f"[0, {limits.alt_limit_m:g}] m (the altitude limit, --alt-limit)")


def check_mission(mission: Mission, limits: Limits | None = None, area: NetworkArea | None = None) -> None:
    """Raise BadInput for the first item that breaks a limit (default `Limits()`); None when all pass."""
    limits = limits or Limits()
    items = mission.items
    if len(items) > limits.max_items:
        raise BadInput(f"the mission has {len(items)} items, more than the limit of {limits.max_items} "
                       "(--max-items); refusing rather than truncating it")
    positioned = [item for item in items if has_position(item)]
    for item in positioned:
        _check_altitude(item, mission, limits)
    if not positioned:
        return
    lat = np.array([item.lat_deg for item in positioned])
    lon = np.array([item.lon_deg for item in positioned])
    if area is not None:
        inside = area.contains_latlon(lat, lon)
        where = (f"the network area ({area.grid.width_m / 1000:g} x {area.grid.height_m / 1000:g} km "
                 f"around {area.frame.lat0:.6f}, {area.frame.lon0:.6f})")
    elif mission.fence:
        ring = [(a / 1e7, b / 1e7) for a, b in mission.fence]
        inside = np.array([point_in_polygon(a, b, ring) for a, b in zip(lat, lon, strict=True)])
        where = "the mission's inclusion fence"
    else:
        return
    for item, ok in zip(positioned, inside, strict=True):
        if not ok:
            raise BadInput(f"{_label(item)}: position {item.lat_deg:.7f}, {item.lon_deg:.7f} "
                           f"is outside {where}")
