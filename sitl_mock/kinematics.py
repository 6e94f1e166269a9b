"""Closed-form motion in the local ENU frame: straight legs at constant speed, and holds.

A leg is fixed once started (start time, start and end point, duration), so the position at
any simulated time is one interpolation, and the time the vehicle comes within a radius of its
target is solved, not stepped. The cost of flying a 70-hour mission is therefore the number of
legs, whatever the speedup.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]  # east, north, up (metres, up above home)


@dataclass(frozen=True)
class Leg:
    """From `start` at `t0` to `end` at `t0 + duration` in a straight line; then stays at `end`."""

    t0: float
    start: Vec3
    end: Vec3
    duration: float

    @property
    def t1(self) -> float:
        return self.t0 + self.duration

    def position(self, t: float) -> Vec3:
        if self.duration <= 0 or t >= self.t1:
            return self.end
        s = max(0.0, (t - self.t0) / self.duration)
        return (self.start[0] + (self.end[0] - self.start[0]) * s,
                self.start[1] + (self.end[1] - self.start[1]) * s,
                self.start[2] + (self.end[2] - self.start[2]) * s)

    def velocity(self, t: float) -> Vec3:
        if self.duration <= 0 or not (self.t0 <= t < self.t1):
            return (0.0, 0.0, 0.0)
        return ((self.end[0] - self.start[0]) / self.duration,
                (self.end[1] - self.start[1]) / self.duration,
                (self.end[2] - self.start[2]) / self.duration)

    @property
    def length(self) -> float:
        return distance(self.start, self.end)

    def time_within(self, radius: float) -> float:
        """When the remaining distance to `end` first drops to `radius` (t0 if already inside)."""
        length = self.length
        if length <= radius or self.duration <= 0:
            return self.t0
        return self.t0 + self.duration * (1.0 - radius / length)

    def heading_deg(self, t: float | None = None) -> float | None:
        """The course flown (constant along a straight leg; None when it does not move across)."""
        de, dn = self.end[0] - self.start[0], self.end[1] - self.start[1]
        if math.hypot(de, dn) < 1e-6:
            return None
        return math.degrees(math.atan2(de, dn)) % 360.0


def distance(a: Vec3, b: Vec3) -> float:
    return math.dist(a, b)


def hold(t0: float, at: Vec3) -> Leg:
    return Leg(t0, at, at, 0.0)


def fly(t0: float, start: Vec3, end: Vec3, speed: float, climb: float, descent: float) -> Leg:
    """A straight leg: horizontal at `speed`, vertical no faster than climb/descent rates."""
    horizontal = math.hypot(end[0] - start[0], end[1] - start[1])
    dz = end[2] - start[2]
    vertical_rate = climb if dz > 0 else descent
    duration = max(horizontal / max(speed, 1e-3), abs(dz) / max(vertical_rate, 1e-3))
    return Leg(t0, start, end, duration)
