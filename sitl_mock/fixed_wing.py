"""A fixed-wing airframe on the simulated timeline: it flies at airspeed or lies on the ground.

The same activities as a multicopter's `Flight` (take off, go to, loiter, land, return), flown
as a plane flies them (ArduPlane's defaults): straight at cruise (never below AIRSPEED_MIN),
turns no tighter than the roll limit allows, a takeoff that climbs forward along its course,
loiters and holds as circles of WP_LOITER_RAD round their point, a return that ends circling
over home, a landing that sinks onto its point. Paths are `sitl_mock.fixed_wing_paths`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl_mock.fixed_wing_paths import (
    CirclePiece,
    Piece,
    StraightPiece,
    WingPath,
    bearing,
    circle_entry,
    turn_towards,
)
from sitl_mock.flight import Event, Flight, Performance
from sitl_mock.kinematics import Vec3

GRAVITY = 9.80665


def _density(amsl_m: float) -> float:
    """The air's density at `amsl_m` from the standard atmosphere's pressure and temperature."""
    pressure = 101325.0 * (1.0 - 2.25577e-5 * amsl_m) ** 5.25588
    return pressure / (287.26 * (288.15 - 0.0065 * amsl_m))


@dataclass
class Wing:
    """What a fixed wing's paths depend on, beside its speeds (ArduPlane parameter names)."""

    loiter_radius_m: float = 60.0  # WP_LOITER_RAD
    rtl_radius_m: float = 0.0  # RTL_RADIUS (0: WP_LOITER_RAD)
    min_speed_ms: float = 9.0  # AIRSPEED_MIN
    max_speed_ms: float = 22.0  # AIRSPEED_MAX
    roll_limit_deg: float = 45.0  # ROLL_LIMIT_DEG
    home_amsl_m: float = 0.0  # the field's height: loiter circles widen with it (`flown_radius`)
    l1_period_s: float = 15.0  # NAVL1_PERIOD (SITL's plane.parm; ArduPlane's own default is 17)
    turn_share: float = 0.745  # the share of the L1 loiter's turn it flies (`settled_radius`)

    def flown_radius(self, radius: float, up: float) -> float:
        """The circle flown for a loiter `radius` at `up` metres above home: ArduPlane's
        AP_L1_Control::loiter_radius with NAVL1_LIM_BANK 0 scales it by EAS2TAS squared,
        which AP_Baro takes from the air's density (here the standard atmosphere's)."""
        return radius * _density(0.0) / _density(self.home_amsl_m + up)

    def settled_radius(self, radius: float, up: float, speed: float) -> float:
        """The circle a loiter of `radius` settles on at `speed`. AP_L1_Control::update_loiter
        asks for the centripetal turn at the distance d flown, v²/d, plus Kx (d - r) outside
        the circle r it widened (`flown_radius`), Kx = (2π / NAVL1_PERIOD)². An airframe that
        turns `turn_share` of what it is asked settles where that share is v²/d. ArduPlane
        SITL's plane turns 0.745 of it: its circles for settings of 21 to 33 m at 16.7 and
        19.2 m/s are within 0.7 m of the model (docs/fixed_wing.md). Not modelled: at
        19.2 m/s it flew no tighter than 42.8 m, however small the setting."""
        r = self.flown_radius(radius, up)
        share = self.turn_share
        if share >= 1.0 or r <= 0.0:
            return r
        kx = (2.0 * math.pi / self.l1_period_s) ** 2
        excess = (1.0 - share) * speed * speed / (share * kx)
        return 0.5 * (r + math.sqrt(r * r + 4.0 * excess))

    def true_speed(self, airspeed: float) -> float:
        """The speed over the ground in still air for an `airspeed` (ArduPlane's targets are
        equivalent airspeeds): EAS2TAS times it, at the field's height."""
        return airspeed * math.sqrt(self.flown_radius(1.0, 0.0))

    def turn_radius(self, speed: float) -> float:
        """The tightest turn at `speed`: a coordinated turn at the roll limit."""
        return speed * speed / (GRAVITY * math.tan(math.radians(self.roll_limit_deg)))


class FixedWingFlight(Flight):
    """`Flight` for an aeroplane: every path in the air ends in a circle, none in a hover."""

    def __init__(self, perf: Performance, wing: Wing) -> None:
        super().__init__(perf)
        self.wing = wing
        self._now = 0.0  # the latest time advanced to
        # A loiter flown on WP_LOITER_RAD: its centre, its way round, and the path flying it.
        self._default_circle: tuple[Vec3, bool, WingPath] | None = None

    def advance(self, now: float) -> int:
        self._now = max(self._now, now)
        return super().advance(now)

    def loiter_radius_changed(self) -> None:
        """WP_LOITER_RAD set while loitering on it: ArduPlane reads it on every update, so the
        plane flies onto the new circle (its schedule, the hold's end, is unchanged)."""
        if self._default_circle is None or self._default_circle[2] is not self.leg:
            return  # not loitering on it (any longer)
        center, clockwise, _ = self._default_circle
        path = self._around(self._now, center, self.wing.loiter_radius_m, clockwise)
        self._default_circle = (center, clockwise, path)

    # -------------------------------------------------------------- the airframe now
    def airspeed(self) -> float:
        """The cruise airspeed, within the airframe's limits (DO_CHANGE_SPEED sets cruise)."""
        return min(max(self.perf.cruise, self.wing.min_speed_ms), self.wing.max_speed_ms)

    def speed(self) -> float:
        """How fast it flies over the ground (still air): the true airspeed."""
        return self.wing.true_speed(self.airspeed())

    def course(self, t: float) -> float:
        """The course now in radians (north on the ground before any flight)."""
        heading = self.leg.heading_deg(t)
        return math.radians(heading) if heading is not None else 0.0

    def _start(self, t: float, pieces: list[Piece], up1: float, goal: tuple[float, float]) -> WingPath:
        up = self.position(t)[2]
        rate = self.perf.climb if up1 >= up else self.perf.descent
        self.leg = WingPath(t, tuple(pieces), up, up1, rate, goal)
        self.landed = False
        return self.leg

    def _track_to(self, t: float, point: tuple[float, float]) -> list[Piece]:
        e, n, _ = self.position(t)
        speed = self.speed()
        return turn_towards((e, n), self.course(t), point, self.wing.turn_radius(speed), speed)

    def _circle_beside(self, point: tuple[float, float], course: float) -> CirclePiece:
        """The clockwise loiter circle that `point`, flown at `course`, lies on."""
        radius = self.wing.loiter_radius_m
        center = (point[0] + radius * math.sin(course + math.pi / 2),
                  point[1] + radius * math.cos(course + math.pi / 2))
        return CirclePiece(center, radius, bearing(center, point), True, math.inf, self.speed())

    def _over(self, t: float, target: Vec3) -> WingPath:
        """Turn, fly straight over `target`, then circle beside it until told otherwise."""
        pieces = self._track_to(t, (target[0], target[1]))
        last = pieces[-1]
        course = last.course if isinstance(last, StraightPiece) and last.length > 0 else self.course(t)
        return self._start(t, [*pieces, self._circle_beside((target[0], target[1]), course)],
                           target[2], (target[0], target[1]))

    def _around(self, t: float, center: Vec3, radius: float, clockwise: bool) -> WingPath:
        """Fly onto the circle of `radius` round `center` (tangentially) and round it for ever."""
        e, n, _ = self.position(t)
        middle = (center[0], center[1])
        radius = self.wing.settled_radius(radius, center[2], self.speed())
        if self._circling(t, middle, radius, clockwise):
            # Already on that circle the same way round (a stay's next loiter): go on round
            # it, as ArduPlane's L1 loiter does, rather than turn back to an entry point.
            circle = CirclePiece(middle, radius, bearing(middle, (e, n)), clockwise, math.inf, self.speed())
            return self._start(t, [circle], center[2], middle)
        entry, angle = circle_entry((e, n), middle, radius, clockwise)
        circle = CirclePiece(middle, radius, angle, clockwise, math.inf, self.speed())
        return self._start(t, [*self._track_to(t, entry), circle], center[2], middle)

    def _circling(self, t: float, middle: tuple[float, float], radius: float, clockwise: bool) -> bool:
        """On the circle round `middle` (within a metre or 2 %) and flying round it that way."""
        e, n, _ = self.position(t)
        if abs(math.dist((e, n), middle) - radius) > max(1.0, 0.02 * radius):
            return False
        tangent = bearing(middle, (e, n)) + (math.pi / 2 if clockwise else -math.pi / 2)
        off = (self.course(t) - tangent + math.pi) % (2 * math.pi) - math.pi
        return abs(off) < math.radians(20.0)

    # -------------------------------------------------------------- activities
    def stop(self, t: float, activity: str = "hold") -> None:
        """In the air: circle where it is (LOITER round the point it is flying over)."""
        if self.landed:
            super().stop(t, activity)
            return
        e, n, up = self.position(t)
        circle = self._circle_beside((e, n), self.course(t))
        self.leg = WingPath(t, (circle,), up, up, 0.0, circle.center)
        self.activity = activity
        self._schedule(math.inf, None)

    def takeoff(self, t: float, alt: float, done: Event) -> None:
        """Climb forward along the course at the climb rate, then circle at `alt`."""
        e, n, up = self.position(t)
        course, speed = self.course(t), self.speed()
        climb_s = max(alt - up, 0.0) / self.perf.climb
        line = StraightPiece((e, n), course, speed * climb_s, speed)
        top = line.at(climb_s)[0]
        circle = self._circle_beside(top, course)
        self.leg = WingPath(t, (line, circle), up, max(alt, up), self.perf.climb, top)
        self.landed = False
        self.activity = "takeoff"
        self._schedule(t + climb_s, self._finish(done))

    def goto(self, t: float, target: Vec3, radius: float, hold_s: float, done: Event,
             on_reached: Event | None = None) -> None:
        """Fly over `target` (reached within `radius`, or over it); a hold is a loiter round it."""
        self.activity = "goto"
        path = self._over(t, target)

        def reached(t_reached: float) -> None:
            if on_reached is not None:
                on_reached(t_reached)
            if hold_s > 0:
                self.loiter(t_reached, target, radius, hold_s, done)
            else:
                self._finish(done)(t_reached)

        self._schedule(max(t, path.time_within(radius)), reached)

    def loiter(self, t: float, target: Vec3, radius: float, hold_s: float, done: Event,
               circle_radius: float = 0.0, clockwise: bool = True) -> None:
        """LOITER_TIME: onto the loiter circle round `target`, `hold_s` on it, then `done`."""
        self.activity = "goto"
        path = self._around(t, target, circle_radius or self.wing.loiter_radius_m, clockwise)
        self._on_default_circle(target, circle_radius, clockwise)
        self._schedule(path.t1 + max(hold_s, 0.0), self._finish(done))

    def _on_default_circle(self, target: Vec3, circle_radius: float, clockwise: bool) -> None:
        if not circle_radius:
            self._default_circle = (target, clockwise, self.leg)

    def loiter_turns(self, t: float, target: Vec3, radius: float, turns: float, circle_radius: float,
                     clockwise: bool, done: Event) -> None:
        """LOITER_TURNS: `turns` times round the item's circle (WP_LOITER_RAD if it has none)."""
        circle = circle_radius or self.wing.loiter_radius_m
        self.activity = "goto"
        path = self._around(t, target, circle, clockwise)
        flown = self.wing.settled_radius(circle, target[2], self.speed())
        self._schedule(path.t1 + turns * 2 * math.pi * flown / self.speed(), self._finish(done))

    def hold_forever(self, t: float, target: Vec3, radius: float, circle_radius: float = 0.0,
                     clockwise: bool = True) -> None:
        """LOITER_UNLIM: round `target` until told otherwise."""
        self.activity = "goto"
        self._around(t, target, circle_radius or self.wing.loiter_radius_m, clockwise)
        self._on_default_circle(target, circle_radius, clockwise)
        self._schedule(math.inf, None)

    def land(self, t: float, touchdown: Event, at: tuple[float, float] | None = None) -> None:
        """Sink onto `at` (or straight ahead): down at the rate that touches down there, no
        faster than the sink rate allows (then further on), wings level on the final line."""
        e, n, up = self.position(t)
        speed = self.speed()
        ahead = [StraightPiece((e, n), self.course(t), 0.0, speed)]
        pieces = self._track_to(t, at) if at is not None else ahead
        to_point_s = sum(p.duration for p in pieces)
        rate = self.perf.descent if to_point_s <= 0 else min(max(up / to_point_s, 0.1), self.perf.descent)
        self.leg = WingPath(t, tuple(pieces), up, 0.0, rate, at or (e, n))
        self.activity = "land"
        self._schedule(t + up / rate, self._touchdown(touchdown))

    def rtl(self, t: float, rtl_alt: float, loiter_s: float, touchdown: Event) -> None:
        """Fly home at the return altitude and circle over it (RTL_RADIUS, else WP_LOITER_RAD);
        `touchdown` is called on arrival over home: a plane's return ends there, in the air."""
        self.activity = "rtl"
        radius = self.wing.rtl_radius_m or self.wing.loiter_radius_m
        path = self._around(t, (0.0, 0.0, rtl_alt), abs(radius), radius > 0)
        self._schedule(path.t1, self._finish(touchdown))
