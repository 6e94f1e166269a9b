"""The circle a fixed wing holds on: its loiter radius set, measured and trimmed (`HoldCircle`).

The setting is not the circle. ArduPlane widens WP_LOITER_RAD by EAS2TAS squared (`Flavour`,
computed), and its L1 loiter then settles outside even that: its circle controller asks for
the centripetal turn plus a correction in proportion to the distance outside, and an airframe
that turns less than it is asked (SITL's plane: about three quarters) settles where the two
balance. On ArduPlane SITL at 16.7 m/s, settings of 33, 25 and 21 m fly 50.5, 42.7 and
39.0 m circles where 40, 30 and 25 were promised, outside a 50-m head at the profile's 40-m
setting. That offset depends on the airframe, its tuning, its speed and the wind, so it is
measured, not modelled: before the flight's epoch, circling the start cell, the loop measures
the circle flown (the median distance over a turn, once the spread over the turn is small) and
sets WP_LOITER_RAD lower by the excess, until the circle is the profile's or a lower setting
no longer tightens it (the airframe's tightest). The loop then holds by the circle measured.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uavmon.errors import OperationFailed
from uavmon.mavlink.params import read_params, write_params

TOLERANCE_M = 2.0  # a circle this much wider than wanted is the one wanted
MAX_CHANGES = 3  # settings tried after the first (SITL needs two)
SETTLE_S = 15.0  # after arriving or a change, before a turn is measured
SETTLED_SPREAD_M = 3.0  # over a measured turn, farthest less nearest from the centre (or 8 % of it)
MAX_TURNS_WAITED = 4  # turns to wait for a settled one before taking the last
FUTILE_SHARE = 0.25  # a change that tightens the circle by less than this share of itself


@dataclass(frozen=True)
class CircleTrial:
    """A loiter setting and the circle flown with it (the median distance from the centre)."""

    setting: float
    circle_m: float
    spread_m: float

    def as_dict(self) -> dict:
        return {"setting": self.setting, "circle_m": round(self.circle_m, 2),
                "spread_m": round(self.spread_m, 2)}


def measured_circle(east: np.ndarray, north: np.ndarray, centre: tuple[float, float]) -> tuple[float, float]:
    """(median distance from `centre`, farthest less nearest) of the reports of one turn."""
    distance = np.hypot(east - centre[0], north - centre[1])
    if len(distance) == 0:
        return math.nan, math.inf
    return float(np.median(distance)), float(np.max(distance) - np.min(distance))


def settled(circle_m: float, spread_m: float) -> bool:
    return spread_m <= max(SETTLED_SPREAD_M, 0.08 * circle_m)


def next_setting(trials: list[CircleTrial], wanted_m: float, flown_for, setting_for) -> float | None:
    """The setting to try after `trials` (None: keep the last one). `flown_for(setting)` is the
    circle the firmware promises for a setting, `setting_for(circle)` the setting it takes for
    one (`Flavour.flown_loiter_radius`, `Flavour.loiter_setting`)."""
    last = trials[-1]
    excess = last.circle_m - wanted_m
    if not math.isfinite(excess) or excess <= TOLERANCE_M or len(trials) > MAX_CHANGES:
        return None
    if len(trials) >= 2:
        before = trials[-2]
        promised = flown_for(before.setting) - flown_for(last.setting)
        if promised > 0 and before.circle_m - last.circle_m < FUTILE_SHARE * promised:
            return None  # the airframe flies no tighter than this
    setting = setting_for(flown_for(last.setting) - excess)
    return None if setting >= last.setting else setting


@dataclass
class HoldCircle:
    """The circle a vehicle that holds by circling flies round a cell's centre (0 for one
    that hovers), and the way round. `wanted_m` is the profile's loiter radius (None: the
    vehicle's own)."""

    vehicle: object
    wanted_m: float | None
    radius_m: float = 0.0
    clockwise: bool = True
    setting: float | None = None
    amsl_m: float = 0.0
    trials: list[CircleTrial] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.radius_m = self.vehicle.flavour.hold_circle_radius_m

    @property
    def adjustable(self) -> bool:
        flavour = self.vehicle.flavour
        return flavour.holds_by_circling and flavour.loiter_radius_param is not None

    def set_before_flight(self, amsl_m: float) -> None:
        """ArduPlane's WP_LOITER_RAD (a NAV_LOITER_TIME carries no radius), widened with
        altitude (`Flavour`): set it so the circle promised at the flight altitude is the
        profile's, confirmed by the vehicle's PARAM_VALUE; with no radius in the profile, read
        the vehicle's. A refusal ends the flight before take-off with the vehicle's answer."""
        if not self.adjustable:
            return
        flavour = self.vehicle.flavour
        name = flavour.loiter_radius_param
        self.amsl_m = amsl_m
        if self.wanted_m is None:
            setting = read_params(self.vehicle.link, [name], bytewise=False).get(name)
            if setting is None:
                raise OperationFailed(f"the vehicle did not report its loiter radius ({name})")
            self.setting = setting
        else:
            self._write(flavour.loiter_setting(self.wanted_m, amsl_m))
        self.clockwise = self.setting >= 0
        self.radius_m = flavour.flown_loiter_radius(self.setting, amsl_m)

    def _write(self, sent: float) -> None:
        flavour = self.vehicle.flavour
        name = flavour.loiter_radius_param
        setting = write_params(self.vehicle.link, {name: (sent, flavour.loiter_radius_param_type)},
                               bytewise=False).get(name)
        if setting is None or abs(setting - sent) > 0.5:
            answer = "nothing" if setting is None else f"{setting:g}"
            raise OperationFailed(f"the vehicle did not take {name} = {sent:g} for a "
                                  f"{self.wanted_m:g}-m loiter (it answered {answer})")
        self.setting = setting

    def trim(self, centre_en: tuple[float, float], speed_mps: float, path, now_ms: Callable[[], float],
             wait: Callable[[Callable[[], bool], float, str], None]) -> None:
        """Circling `centre_en` (the start cell, before the epoch): measure the circle flown,
        lower the setting by its excess over the profile's radius until it is that or tightens
        no more (see the module docstring); then hold by the circle measured."""
        if not self.adjustable or self.wanted_m is None:
            return
        flavour = self.vehicle.flavour

        def flown_for(setting: float) -> float:
            return flavour.flown_loiter_radius(setting, self.amsl_m)

        def setting_for(circle_m: float) -> float:
            return flavour.loiter_setting(circle_m, self.amsl_m)

        while True:
            trial = self._measure(centre_en, speed_mps, path, now_ms, wait)
            self.trials.append(trial)
            if math.isfinite(trial.circle_m):
                self.radius_m = trial.circle_m
            setting = next_setting(self.trials, self.wanted_m, flown_for, setting_for)
            if setting is None:
                return
            self._write(setting)

    def _measure(self, centre_en, speed_mps, path, now_ms, wait) -> CircleTrial:
        """The circle over the first settled turn after SETTLE_S (or the last of
        MAX_TURNS_WAITED turns)."""
        start_ms = now_ms() + SETTLE_S * 1000.0
        circle_m, spread_m = math.nan, math.inf
        for _ in range(MAX_TURNS_WAITED):
            turn_ms = 1000.0 * 2.0 * math.pi * max(self.radius_m, 1.0) / max(speed_mps, 1.0)
            end_ms = start_ms + turn_ms
            wait(lambda end=end_ms: now_ms() >= end, (end_ms - now_ms()) / 1000.0 + 60.0,
                 "the vehicle to fly a turn of its loiter circle")
            t, east, north, _, _ = path.since(start_ms)
            inside = t <= end_ms
            circle_m, spread_m = measured_circle(east[inside], north[inside], centre_en)
            if settled(circle_m, spread_m):
                break
            start_ms = end_ms
        return CircleTrial(float(self.setting), circle_m, spread_m)

    def outside(self, reach_m: float, speed_mps: float) -> str | None:
        """A warning when the circle measured is outside the heads' range (the airframe
        flies no tighter at this speed), else None."""
        if not self.trials or self.radius_m <= reach_m:
            return None
        return (f"warning: the vehicle circles {self.radius_m:.1f} m from a cell's centre at "
                f"{speed_mps:.1f} m/s, outside the heads' {reach_m:g}-m range, however its loiter "
                "radius is set: it will collect only part of each hold")

    def record(self) -> list[dict]:
        return [trial.as_dict() for trial in self.trials]
