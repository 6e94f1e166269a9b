"""The flight loop's battery: what the plan says is left, what the vehicle says, and the swaps.

The loop keeps the simulator's ledger (`uavmon.sim.endurance`): every leg costs what
`FlightEnergy.visit_cost` says, a return what `swap_times` says, and a swap refills it. So a
flight returns, lands and takes off again at the rounds `uavmon simulate` does. A real
aircraft also draws what no model has (wind, a heavier payload, an old pack), so the vehicle's
own battery report is trusted too, whichever says less:

- its meter (BATTERY_STATUS energy_consumed, else the percentage) since the plan's flight
  began (the plan's UAV starts each flight full, over home at altitude), against the
  profile's price of the path the vehicle really flew meanwhile (its position reports:
  cruising or hovering). What it drew beyond that comes off the ledger: a vehicle that draws
  more than its profile says returns early. What the loop's own schedule costs beyond the
  plan (faster legs and longer holds, a late next waypoint) is priced by the path, so it
  does not move the plan's returns;
- its absolute charge (the percentage, rounded down as firmware sends it, less holding since
  the report), which must still bring it over home with what its landing draws
  (`landing_wh`: the descent as the last one took, at hold_w; before any, twice the first
  take-off's climb). The plan leaves the climb before its flight and the descent after it
  to the reserve; this is where a reserve too small for them shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavmon.model.energy import WH_PER_WS, FlightEnergy
from uavmon.model.vehicle import VehicleProfile
from uavmon.sim.endurance import HOME_CELL, swap_times
from uavmon.sim.metrics import EnduranceStats
from uavmon.sim.scenario import Scenario

MOVING_MPS = 0.5  # a report faster than this flies a leg


@dataclass(frozen=True)
class BatteryReport:
    """The vehicle's last battery report: percent left, energy drawn if it says, its age."""

    pct: int | None
    used_wh: float | None
    age_s: float

    def meter_wh(self, full_wh: float) -> float:
        """Energy drawn by the vehicle's count (its Wh if it reports them, else from percent)."""
        if self.used_wh is not None:
            return self.used_wh
        return (1.0 - (self.pct or 0) / 100.0) * full_wh

    def charge_wh(self, full_wh: float, hold_w: float) -> float | None:
        """What its percentage leaves now, rounded down as firmware sends it."""
        if self.pct is None:
            return None
        return self.pct / 100.0 * full_wh - hold_w * max(self.age_s, 0.0) * WH_PER_WS


@dataclass(frozen=True)
class Return:
    """A return decided after round `k`: when the UAV is over home (plan time) and the round
    it takes off again in (None: the mission ends first)."""

    landed_s: float
    takeoff_round: int | None

    def takeoff_s(self, round_s: float) -> float | None:
        return None if self.takeoff_round is None else self.takeoff_round * round_s


def path_energy_wh(profile: VehicleProfile, boot_ms: np.ndarray, v_east: np.ndarray, v_north: np.ndarray,
                   until_ms: float) -> float:
    """The profile's price of a reported path up to `until_ms`: cruise_w from each report that
    moves to the next, hold_w from each that hovers (a climb or a descent in place too)."""
    if len(boot_ms) == 0:
        return 0.0
    ends = np.append(boot_ms[1:], max(until_ms, boot_ms[-1]))
    seconds = np.clip(np.minimum(ends, until_ms) - boot_ms, 0.0, None) / 1000.0
    moving = np.hypot(v_east, v_north) > MOVING_MPS
    power = np.where(moving, profile.cruise_w, profile.hold_w)
    return float(np.sum(power * seconds)) * WH_PER_WS


class FlightBattery:
    """The ledger of one flight on `profile` (see the module docstring)."""

    def __init__(self, profile: VehicleProfile, scenario: Scenario) -> None:
        self.energy = FlightEnergy(profile, scenario.grid, scenario.params, HOME_CELL)
        self.horizon_s = scenario.horizon_s
        self.last_round = scenario.n_rounds
        self.left_wh = self.energy.full_wh
        self.lowest_wh = self.energy.full_wh
        self.used_wh = 0.0
        self.heading: float | None = None
        self.flights = 1
        self.ground_s = 0.0
        self.returns_on_excess = 0  # returns called by the vehicle's draw beyond its profile
        self.returns_on_charge = 0  # ... by its absolute charge
        self._meter_at_start: float | None = None
        self.flight_start_ms = 0.0
        self.landing_wh = profile.reserve_wh / 2  # what a landing draws (`landed_after`, `took_off_in`)

    def took_off_in(self, climb_s: float) -> None:
        """The first take-off climbed for `climb_s`: until a landing is measured, one is
        taken as twice that, hovering (a copter descends slower than it climbs)."""
        self.landing_wh = 2 * self.profile.hold_w * climb_s * WH_PER_WS

    def landed_after(self, descent_s: float) -> None:
        """A landing took `descent_s` from over home to touchdown."""
        self.landing_wh = self.profile.hold_w * descent_s * WH_PER_WS

    @property
    def profile(self) -> VehicleProfile:
        return self.energy.profile

    def start_flight(self, report: BatteryReport | None, start_ms: float) -> None:
        """The plan's flight starts at `start_ms` (time_boot_ms; t = 0, or a take-off round):
        the vehicle's meter reading then, against which its draw in flight is measured."""
        self._meter_at_start = None if report is None else report.meter_wh(self.energy.full_wh)
        self.flight_start_ms = start_ms

    def excess_wh(self, report: BatteryReport | None, path_wh: float) -> float | None:
        """What the vehicle's meter says it drew in this flight beyond what the profile
        prices the path it flew at (`path_wh`, up to the report): none if it drew less."""
        if report is None or self._meter_at_start is None:
            return None
        return max(0.0, report.meter_wh(self.energy.full_wh) - self._meter_at_start - path_wh)

    def left_for_decision(self, excess_wh: float | None) -> float:
        """The ledger, less what the vehicle drew beyond the profile."""
        return self.left_wh - (excess_wh or 0.0)

    def must_return(self, cell: int, target: int, excess_wh: float | None, charge_wh: float | None) -> bool:
        """Would the leg to `target` eat into the reserve: by the ledger, by the ledger less
        the vehicle's excess draw, or, on its absolute charge, below what its landing draws?"""
        energy, heading = self.energy, self.heading
        if not energy.affordable(self.left_wh, cell, target, heading):
            return True
        by_excess = excess_wh is not None and not energy.affordable(self.left_wh - excess_wh, cell, target,
                                                                    heading)
        floor = energy.reserve_wh - self.landing_wh
        by_charge = charge_wh is not None and not energy.affordable(charge_wh + floor, cell, target, heading)
        self.returns_on_excess += by_excess
        self.returns_on_charge += by_charge and not by_excess
        return by_excess or by_charge

    def fly_leg(self, cell: int, target: int) -> int:
        """The leg is flown: spend it as the simulator does. Its rounds, as the simulator counts
        them on a battery (a fixed wing's turn onto the leg included)."""
        cost, rounds, self.heading = self.energy.visit_cost(cell, target, self.heading)
        self._spend(cost)
        return rounds

    def fly_home(self, cell: int, k: int) -> Return:
        """Return after round `k` from `cell`: spend the way home, account the ground time
        and the fresh pack as the simulator does."""
        seconds, landed, k_off = swap_times(self.energy, cell, self.heading, k)
        self._spend(self.energy.leg_wh(seconds, 0.0))
        self.heading = None
        if landed > self.horizon_s:
            return Return(landed, None)
        round_s = self.energy.params.round_s
        if k_off > self.last_round:
            self.ground_s += self.horizon_s - landed
            return Return(landed, None)
        self.ground_s += k_off * round_s - landed
        self.left_wh = self.energy.full_wh
        self.flights += 1
        return Return(landed, k_off)

    def stats(self) -> EnduranceStats:
        return EnduranceStats(self.flights, self.ground_s, self.used_wh, self.lowest_wh)

    def _spend(self, wh: float) -> None:
        self.left_wh -= wh
        self.used_wh += wh
        self.lowest_wh = min(self.lowest_wh, self.left_wh)



# The low-battery failsafe parameters, per flavour (uavmon.mavlink.flavour names).
FAILSAFE_PARAMS = {
    "ArduPilot": ("BATT_CAPACITY", "BATT_LOW_MAH", "BATT_FS_LOW_ACT", "BATT_CRT_MAH", "BATT_FS_CRT_ACT"),
    "PX4": ("COM_LOW_BAT_ACT", "BAT_CRIT_THR", "BAT_EMERGEN_THR"),
}


def failsafe_conflict(flavour: str, params: dict[str, float], reserve: float) -> str | None:
    """Why the vehicle's low-battery failsafe would act before the planned return: a level
    with an action at or above the reserve the plan brings home. None if it would not."""
    if flavour == "ArduPilot":
        capacity = params.get("BATT_CAPACITY", 0.0)
        for level, act in (("BATT_LOW_MAH", "BATT_FS_LOW_ACT"), ("BATT_CRT_MAH", "BATT_FS_CRT_ACT")):
            mah, action = params.get(level, 0.0), params.get(act, 0.0)
            if action > 0 and mah > 0 and capacity > 0 and mah >= reserve * capacity:
                return (f"{level} = {mah:g} mAh with {act} = {action:g} acts at {100 * mah / capacity:.0f} % "
                        f"of BATT_CAPACITY = {capacity:g}, not below the {100 * reserve:g} % reserve")
        return None
    action = params.get("COM_LOW_BAT_ACT", 0.0)
    for level in ("BAT_CRIT_THR", "BAT_EMERGEN_THR"):
        if action in (2, 3) and params.get(level, 0.0) >= reserve:
            return (f"COM_LOW_BAT_ACT = {action:g} acts at {level} = {params[level]:g}, not below the "
                    f"{100 * reserve:g} % reserve")
    return None
