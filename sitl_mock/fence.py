"""The vehicle-side geofence and altitude limit, which refuse mission items up front.

Zones come from the uploaded fence list (MAV_MISSION_TYPE_FENCE: polygon vertices whose
param1 is the vertex count, circles whose param1 is the radius) or from a fence given at start.
ArduPilot requires a point inside every inclusion zone, PX4 inside at least one; both require
it outside every exclusion zone. Neither firmware checks this at upload time (ArduPilot
enforces the fence in flight, PX4's feasibility check runs after the upload); the mock refuses
at upload, the earliest moment a ground station can be told.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from uavmon.mission.items import MissionItem

POLY_INCLUSION, POLY_EXCLUSION, CIRCLE_INCLUSION, CIRCLE_EXCLUSION = 5001, 5002, 5003, 5004
EN = tuple[float, float]


@dataclass(frozen=True)
class Zone:
    inclusion: bool
    polygon: tuple[EN, ...] = ()
    centre: EN | None = None
    radius: float = 0.0

    def contains(self, p: EN) -> bool:
        if self.centre is not None:
            return math.dist(p, self.centre) <= self.radius
        return point_in_polygon(p, self.polygon)


def point_in_polygon(p: EN, polygon: Sequence[EN]) -> bool:
    """Even-odd rule; points on an edge count as inside."""
    x, y = p
    inside = False
    n = len(polygon)
    for i in range(n):
        (x1, y1), (x2, y2) = polygon[i], polygon[(i + 1) % n]
        if _on_segment(p, (x1, y1), (x2, y2)):
            return True
        if (y1 > y) != (y2 > y):
            x_cross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if x < x_cross:
                inside = not inside
    return inside


def _on_segment(p: EN, a: EN, b: EN, tol: float = 1e-6) -> bool:
    cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    if abs(cross) > tol * max(1.0, math.dist(a, b)):
        return False
    return (min(a[0], b[0]) - tol <= p[0] <= max(a[0], b[0]) + tol
            and min(a[1], b[1]) - tol <= p[1] <= max(a[1], b[1]) + tol)


def zones_from_items(items: Sequence[MissionItem], to_en: Callable[[MissionItem], EN]) -> list[Zone]:
    """Group consecutive polygon vertices (param1 = vertex count) into zones."""
    zones: list[Zone] = []
    i = 0
    while i < len(items):
        item = items[i]
        if item.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION):
            zones.append(Zone(item.command == CIRCLE_INCLUSION, centre=to_en(item),
                              radius=float(item.param1)))
            i += 1
        elif item.command in (POLY_INCLUSION, POLY_EXCLUSION):
            count = max(round(item.param1), 1)
            vertices = [to_en(v) for v in items[i:i + count] if v.command == item.command]
            if len(vertices) >= 3:
                zones.append(Zone(item.command == POLY_INCLUSION, polygon=tuple(vertices)))
            i += max(count, 1)
        else:
            i += 1
    return zones


def fence_refusal(p: EN, zones: Sequence[Zone], inside_all: bool) -> str | None:
    """Why `p` breaks the fence, or None when it is allowed."""
    inclusions = [z for z in zones if z.inclusion]
    if inclusions:
        inside = [z.contains(p) for z in inclusions]
        if not (all(inside) if inside_all else any(inside)):
            return "outside the inclusion fence"
    if any(z.contains(p) for z in zones if not z.inclusion):
        return "inside an exclusion fence"
    return None
