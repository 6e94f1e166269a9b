"""What the airframe is doing: one motion leg at a time, and the next event on the timeline.

Activities (take off, go to a point and hold, land, return to launch, hold) are chains of
legs. Each schedules one event (reached, hold over, touched down, ...) at a time solved in
closed form; `advance(now)` fires the events that are due, in order, each at its own exact
simulated time, so nothing depends on how often the loop wakes up.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from sitl_mock.kinematics import Leg, Vec3, fly, hold

Event = Callable[[float], None]

LANDED_ON_GROUND, LANDED_IN_AIR, LANDED_TAKEOFF, LANDED_LANDING = 1, 2, 3, 4


@dataclass
class Performance:
    """Speeds the airframe flies at (the flavour's defaults, changed by DO_CHANGE_SPEED)."""

    cruise: float
    climb: float
    descent: float  # the last metres of a landing (ArduCopter LAND_SPEED)
    descent_fast: float | None = None  # above `slow_below_m` (WPNAV_SPEED_DN; None: `descent` all the way)
    slow_below_m: float = 10.0  # LAND_ALT_LOW

    def landing_legs(self, t: float, at: Vec3) -> list[Leg]:
        """A descent from `at` to the ground below: fast down to `slow_below_m`, then slow."""
        e, n, up = at
        if self.descent_fast is None or up <= self.slow_below_m:
            return [fly(t, at, (e, n, 0.0), self.cruise, self.climb, self.descent)]
        fast = fly(t, at, (e, n, self.slow_below_m), self.cruise, self.climb, self.descent_fast)
        return [fast, fly(fast.t1, fast.end, (e, n, 0.0), self.cruise, self.climb, self.descent)]


class Flight:
    """The airframe's state on the simulated timeline."""

    def __init__(self, perf: Performance) -> None:
        self.perf = perf
        self.on_leg_end: Callable[[Leg, float], None] | None = None  # the battery's meter
        self._leg = hold(0.0, (0.0, 0.0, 0.0))
        self.landed = True
        self.activity = "idle"
        self._event_t = float("inf")
        self._event: Event | None = None

    @property
    def leg(self) -> Leg:
        return self._leg

    @leg.setter
    def leg(self, new: Leg) -> None:
        """A new leg from its t0: the one flown until then is told to `on_leg_end` first."""
        if self.on_leg_end is not None:
            self.on_leg_end(self._leg, new.t0)
        self._leg = new

    # -------------------------------------------------------------- queries
    def position(self, t: float) -> Vec3:
        return self.leg.position(t)

    def velocity(self, t: float) -> Vec3:
        return self.leg.velocity(t)

    def heading_deg(self, t: float | None = None) -> float | None:
        return self.leg.heading_deg(t)

    def landed_state(self) -> int:
        if self.landed:
            return LANDED_ON_GROUND
        if self.activity == "takeoff":
            return LANDED_TAKEOFF
        if self.activity in ("land", "rtl-descend"):
            return LANDED_LANDING
        return LANDED_IN_AIR

    @property
    def next_event_t(self) -> float:
        return self._event_t

    # -------------------------------------------------------------- timeline
    def _schedule(self, t: float, event: Event | None) -> None:
        self._event_t = t if event is not None else float("inf")
        self._event = event

    def advance(self, now: float) -> int:
        """Fire every event due by `now`, oldest first (an event may schedule the next);
        how many fired."""
        fired = 0
        while fired < 100_000 and self._event is not None and self._event_t <= now:
            event, t = self._event, self._event_t
            self._schedule(float("inf"), None)
            event(t)
            fired += 1
        return fired

    def _move(self, t: float, target: Vec3, speed: float | None = None) -> Leg:
        here = self.position(t)
        self.leg = fly(t, here, target, speed or self.perf.cruise, self.perf.climb, self.perf.descent)
        if target[2] > 0.05:
            self.landed = False
        return self.leg

    # -------------------------------------------------------------- activities
    def stop(self, t: float, activity: str = "hold") -> None:
        """Stop where it is (hold/loiter; on the ground it just sits)."""
        self.leg = hold(t, self.position(t))
        self.activity = "idle" if self.landed else activity
        self._schedule(float("inf"), None)

    def settle(self, t: float) -> None:
        """Finish the current leg to its end point and hold there (PX4 loiters at the last item)."""
        self.activity = "idle" if self.landed else "hold"
        self._schedule(float("inf"), None)

    def takeoff(self, t: float, alt: float, done: Event) -> None:
        e, n, up = self.position(t)
        self.activity = "takeoff"
        leg = self._move(t, (e, n, max(alt, up)))
        self._schedule(leg.t1, self._finish(done))

    def goto(self, t: float, target: Vec3, radius: float, hold_s: float, done: Event,
             on_reached: Event | None = None) -> None:
        """Fly to `target`; after coming within `radius`, wait `hold_s`, then `done`."""
        self.activity = "goto"
        leg = self._move(t, target)
        reach_t = max(t, leg.time_within(radius))

        def reached(t_reached: float) -> None:
            if on_reached is not None:
                on_reached(t_reached)
            self._schedule(t_reached + max(hold_s, 0.0), self._finish(done))

        self._schedule(reach_t, reached)

    def hold_forever(self, t: float, target: Vec3, radius: float, circle_radius: float = 0.0,
                     clockwise: bool = True) -> None:
        """Fly to `target` and stay (LOITER_UNLIM; a multicopter hovers there, so the circle's
        radius and direction, which a fixed wing flies, do not matter)."""
        self.activity = "goto"
        self._move(t, target)
        self._schedule(float("inf"), None)

    def loiter(self, t: float, target: Vec3, radius: float, hold_s: float, done: Event,
               circle_radius: float = 0.0, clockwise: bool = True) -> None:
        """LOITER_TIME: come within `radius` of `target`, stay `hold_s`, then `done`."""
        self.goto(t, target, radius, hold_s, done)

    def loiter_turns(self, t: float, target: Vec3, radius: float, turns: float, circle_radius: float,
                     clockwise: bool, done: Event) -> None:
        """LOITER_TURNS: a multicopter hovers as long as the turns would take at cruise."""
        hold_s = turns * 2 * math.pi * (circle_radius or 10.0) / self.perf.cruise
        self.goto(t, target, radius, hold_s, done)

    def land(self, t: float, touchdown: Event, at: tuple[float, float] | None = None) -> None:
        """Optionally fly to (east, north) at the current height, then descend and land."""
        e, n, up = self.position(t)
        if at is not None and (abs(at[0] - e) > 0.5 or abs(at[1] - n) > 0.5):
            self.activity = "goto"
            leg = self._move(t, (at[0], at[1], up))
            self._schedule(leg.t1, lambda t2: self.land(t2, touchdown))
            return
        self.activity = "land"
        self._descend(self.perf.landing_legs(t, (e, n, up)), touchdown)

    def rtl(self, t: float, rtl_alt: float, loiter_s: float, touchdown: Event) -> None:
        """Climb to the return altitude, fly home, loiter `loiter_s`, descend and land."""
        e, n, up = self.position(t)
        self.activity = "rtl"
        cruise_alt = max(up, rtl_alt)
        climb = self._move(t, (e, n, cruise_alt))

        def go_home(t1: float) -> None:
            leg = self._move(t1, (0.0, 0.0, cruise_alt))
            self._schedule(leg.t1 + loiter_s, descend)

        def descend(t2: float) -> None:
            self.activity = "rtl-descend"
            self._descend(self.perf.landing_legs(t2, self.position(t2)), touchdown)

        self._schedule(climb.t1, go_home)

    def _descend(self, legs: list[Leg], touchdown: Event) -> None:
        """Fly the landing's legs in turn, then touch down."""
        self.leg = legs[0]
        if len(legs) == 1:
            self._schedule(self.leg.t1, self._touchdown(touchdown))
            return
        self._schedule(self.leg.t1, lambda t: self._descend(legs[1:], touchdown))

    def _finish(self, done: Event) -> Event:
        def finished(t: float) -> None:
            self.activity = "hold" if not self.landed else "idle"
            done(t)
        return finished

    def _touchdown(self, touchdown: Event) -> Event:
        def landed(t: float) -> None:
            e, n, _ = self.position(t)
            self.leg = hold(t, (e, n, 0.0))  # on the ground, whatever rounding the descent left
            self.landed = True
            self.activity = "idle"
            touchdown(t)
        return landed
