"""Where a fixed wing should fly into its loiter circle: on the circle's tangent.

An autopilot told to loiter round a point it is heading straight for (ArduPlane's L1 loiter)
flies on towards the centre, passes it and swings out on the far side before it settles, about
one turn later: on ArduPlane SITL 55-70 m out for a 40-m circle, outside a 50-m head, for most
of a short visit. Sent first to the point where its straight track touches the circle, going
the circle's way round, it is on the circle when the loiter starts (the same SITL airframe:
at most 47.6 m out for a 42.7-m circle). docs/fixed_wing.md has the measurements.
"""

from __future__ import annotations

import math

from uavmon.geo.circles import EN, circle_entry

MIN_DISTANCE_RADII = 1.5  # closer than this there is no straight track to the circle to speak of


def tangent_entry(start: EN, centre: EN, radius_m: float, clockwise: bool) -> EN | None:
    """The point where a straight track from `start` touches the circle of `radius_m` round
    `centre` so that flying on round it goes clockwise (the centre on the right) or not; None
    when `start` is within `MIN_DISTANCE_RADII` of the circle's radius from the centre."""
    if radius_m <= 0 or math.dist(start, centre) < MIN_DISTANCE_RADII * radius_m:
        return None
    return circle_entry(start, centre, radius_m, clockwise)[0]
