"""Closed-form paths of a fixed-wing aircraft: turns limited by the turn rate, straight lines at
cruise, and circles round a point. It never stops in the air: a path ends in a circle, or
(a landing) on the ground, where the straight line it sank along meets it.

A path is fixed once started, so the position at any simulated time is one lookup, like the
multicopter's straight legs (`sitl_mock.kinematics`). Angles are bearings (radians clockwise
from north); a circle flown clockwise (as seen from above, ArduPlane's default for a positive
loiter radius) has its bearing from the centre growing with time. Heights change at a
vertical rate of their own along the path (TECS climbs or sinks while the track is flown).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl_mock.kinematics import Vec3
from uavmon.geo.circles import EN, bearing, circle_entry
from uavmon.geo.circles import on_circle as _on_circle

__all__ = ["bearing", "circle_entry"]  # the geometry the airframe's paths use, shared with uavmon

MIN_SPEED = 0.1


@dataclass(frozen=True)
class StraightPiece:
    """Straight at `speed` from `start` on bearing `course` for `length` metres."""

    start: EN
    course: float
    length: float
    speed: float

    @property
    def duration(self) -> float:
        return self.length / self.speed

    def at(self, s: float) -> tuple[EN, float]:
        """(east, north) and heading `s` seconds in (beyond the end it goes on straight)."""
        d = s * self.speed
        east, north = self.start[0] + d * math.sin(self.course), self.start[1] + d * math.cos(self.course)
        return (east, north), self.course


@dataclass(frozen=True)
class CirclePiece:
    """Round `center` at `radius`, from bearing `angle0`, `sweep` radians (inf: for ever)."""

    center: EN
    radius: float
    angle0: float
    clockwise: bool
    sweep: float
    speed: float

    @property
    def duration(self) -> float:
        return self.sweep * self.radius / self.speed

    def at(self, s: float) -> tuple[EN, float]:
        turned = s * self.speed / self.radius
        angle = self.angle0 + (turned if self.clockwise else -turned)
        heading = angle + (math.pi / 2 if self.clockwise else -math.pi / 2)
        return _on_circle(self.center, self.radius, angle), heading


Piece = StraightPiece | CirclePiece


@dataclass(frozen=True)
class WingPath:
    """Pieces flown one after the other from `t0`; the height goes from `up0` towards `up1` at
    `vertical_rate`. `goal` is the point the path is for (a waypoint, a loiter centre)."""

    t0: float
    pieces: tuple[Piece, ...]
    up0: float
    up1: float
    vertical_rate: float
    goal: EN

    def _piece_at(self, t: float) -> tuple[Piece, float]:
        s = max(t - self.t0, 0.0)
        for piece in self.pieces[:-1]:
            if s < piece.duration:
                return piece, s
            s -= piece.duration
        return self.pieces[-1], s

    def _up(self, t: float) -> float:
        climbed = max(t - self.t0, 0.0) * self.vertical_rate
        if self.up1 >= self.up0:
            return min(self.up1, self.up0 + climbed)
        return max(self.up1, self.up0 - climbed)

    def position(self, t: float) -> Vec3:
        piece, s = self._piece_at(t)
        (e, n), _ = piece.at(s)
        return (e, n, self._up(t))

    def heading(self, t: float) -> float:
        piece, s = self._piece_at(t)
        return piece.at(s)[1]

    def heading_deg(self, t: float | None = None) -> float | None:
        return math.degrees(self.heading(self.t0 if t is None else t)) % 360.0

    def velocity(self, t: float) -> Vec3:
        piece, _ = self._piece_at(t)
        course = self.heading(t)
        climbing = self._up(t) != self.up1
        vu = (self.vertical_rate if self.up1 > self.up0 else -self.vertical_rate) if climbing else 0.0
        return (piece.speed * math.sin(course), piece.speed * math.cos(course), vu)

    def time_until(self, index: int) -> float:
        """When piece `index` begins."""
        return self.t0 + sum(p.duration for p in self.pieces[:index])

    @property
    def t1(self) -> float:
        """When the last piece begins (a circle goes on for ever)."""
        return self.time_until(len(self.pieces) - 1)

    def time_within(self, radius: float) -> float:
        """When the track first comes within `radius` of `goal` on its straight part, or the
        start of the last piece (the circle round the goal, or the goal itself)."""
        t = self.t0
        for piece in self.pieces:
            if isinstance(piece, StraightPiece):
                along = (self.goal[0] - piece.start[0]) * math.sin(piece.course) + \
                    (self.goal[1] - piece.start[1]) * math.cos(piece.course)
                across = math.dist(self.goal, piece.start) ** 2 - along ** 2
                if across <= radius ** 2:
                    reach = along - math.sqrt(max(radius ** 2 - across, 0.0))
                    if reach <= piece.length:
                        return t + max(reach, 0.0) / piece.speed
            t += piece.duration if math.isfinite(piece.duration) else 0.0
        return self.t1


def turn_towards(here: EN, course: float, target: EN, turn_radius: float, speed: float) -> list[Piece]:
    """The turn (at most one circle's worth, the shorter way round) that points the aircraft at
    `target`, then the straight line there. A target inside both turning circles is flown at
    straight (it is too close to turn onto)."""
    if math.dist(here, target) < 1e-6:
        return [StraightPiece(here, course, 0.0, speed)]
    offside = math.sin(bearing(here, target) - course)  # > 0: the target is to the right
    for clockwise in ((offside >= 0), (offside < 0)):
        side = course + (math.pi / 2 if clockwise else -math.pi / 2)
        center = _on_circle(here, turn_radius, side)
        d = math.dist(center, target)
        if d <= turn_radius:
            continue
        beta = math.acos(turn_radius / d)
        to_target = bearing(center, target)
        exit_angle = to_target - beta if clockwise else to_target + beta
        start_angle = bearing(center, here)
        sweep = ((exit_angle - start_angle) if clockwise else (start_angle - exit_angle)) % (2 * math.pi)
        exit_point = _on_circle(center, turn_radius, exit_angle)
        pieces: list[Piece] = []
        if sweep > 1e-6:
            pieces.append(CirclePiece(center, turn_radius, start_angle, clockwise, sweep, speed))
        pieces.append(StraightPiece(exit_point, bearing(exit_point, target), math.dist(exit_point, target),
                                    speed))
        return pieces
    return [StraightPiece(here, bearing(here, target), math.dist(here, target), speed)]
