"""Circles in the local east-north plane: where a straight track joins one on its tangent.

Angles are bearings (radians clockwise from north). A circle flown clockwise (seen from above,
ArduPlane's way for a positive loiter radius) has its bearing from the centre growing with
time and its centre on the right of the track. Shared by the loop, which sends a fixed wing
to the point first (`uavmon.fly.loiter_entry`), and by the mock plane, which flies there.
"""

from __future__ import annotations

import math

EN = tuple[float, float]


def bearing(a: EN, b: EN) -> float:
    """From `a` to `b`."""
    return math.atan2(b[0] - a[0], b[1] - a[1])


def on_circle(center: EN, radius: float, angle: float) -> EN:
    """The point of the circle at bearing `angle` from its centre."""
    return (center[0] + radius * math.sin(angle), center[1] + radius * math.cos(angle))


def circle_entry(here: EN, center: EN, radius: float, clockwise: bool) -> tuple[EN, float]:
    """Where a straight line from `here` joins the circle round `center` tangentially in the
    circle's direction, and that point's bearing from the centre (inside it: the nearest point)."""
    d = math.dist(here, center)
    from_center = bearing(center, here) if d > 1e-6 else 0.0
    if d <= radius:
        return on_circle(center, radius, from_center), from_center
    beta = math.acos(radius / d)
    angle = from_center + beta if clockwise else from_center - beta
    return on_circle(center, radius, angle), angle
