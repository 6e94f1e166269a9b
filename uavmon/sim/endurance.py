"""One run on a real battery: the safety layer on the planner seam, for every planner.

`engine.fly` is the paper's UAV, which never lands. Here the UAV carries a `VehicleProfile`'s
battery, and before each leg the layer asks `FlightEnergy.affordable`: can it fly there,
hold until that round ends, and still get home with the reserve? When it cannot, the UAV
flies home, lands, spends the turnaround (at least one round) on the ground, takes off on a
full battery and flies the leg the planner had asked for: the paper's planners run unchanged
inside the layer, each of their decisions answered by the visit they chose. The heads keep
buffering meanwhile, so what waits keeps losing value.

A planner that `PlansOwnReturns` is told the battery and decides with it (`LAND` to go home
now); it hears the handovers at home too. The layer still refuses any leg it cannot afford.

Handovers at home: one at the landing (the UAV is at the head of the home cell) and one at
take-off; both count in the metrics. The path stays at home while on the ground.
"""

from __future__ import annotations

import numpy as np

from uavmon.model.energy import FlightEnergy
from uavmon.model.grid import START_CELL
from uavmon.model.vehicle import VehicleProfile
from uavmon.planners.base import LAND, Planner, PlansOwnReturns, Visit, tell_mission_end
from uavmon.sim.engine import FlightLog, _checked_cell, fly
from uavmon.sim.heads import ClusterHeads
from uavmon.sim.metrics import EnduranceStats
from uavmon.sim.scenario import Scenario

HOME_CELL = START_CELL  # take-off, landing and swaps at the paper's start D


def fly_vehicle(scenario: Scenario, planner: Planner, vehicle: VehicleProfile, rng: np.random.Generator,
                own_returns: bool = True) -> tuple[FlightLog, EnduranceStats]:
    """Fly `planner` on `vehicle` until the horizon. An unlimited vehicle is `engine.fly`
    exactly. `own_returns=False` flies a `PlansOwnReturns` planner behind the plain layer."""
    if not vehicle.limited:
        log = fly(scenario, planner, rng)
        return log, EnduranceStats(flights=1, ground_s=0.0, energy_wh=0.0, lowest_wh=float("inf"))
    energy = FlightEnergy(vehicle, scenario.grid, scenario.params, HOME_CELL)
    energy.check_reach()
    return _Flight(scenario, planner, energy, own_returns).run(rng)


def swap_times(energy: FlightEnergy, cell: int, heading: float | None, k: int) -> tuple[float, float, int]:
    """A return from `cell` when round `k` ends: (seconds flying home, when it is over home
    and lands, the round it takes off again in: after the turnaround, at least the next).
    The flight loop (`uavmon.fly.battery`) swaps by the same times."""
    round_s = energy.params.round_s
    seconds = energy.leg(cell, HOME_CELL, heading)[0] if cell != HOME_CELL else 0.0
    landed = k * round_s + seconds
    k_off = max(int(np.ceil((landed + energy.profile.turnaround_s) / round_s - 1e-9)), k + 1)
    return seconds, landed, k_off


class _Flight:
    """The state of one run on a battery (one object, so the loop reads plainly)."""

    def __init__(self, scenario: Scenario, planner: Planner, energy: FlightEnergy, own_returns: bool) -> None:
        self.scenario, self.planner, self.energy = scenario, planner, energy
        self.steers = own_returns and isinstance(planner, PlansOwnReturns)
        self.heads = ClusterHeads(scenario)
        self.round_s = scenario.params.round_s
        self.visits: list[Visit] = []
        self.cells: list[int] = [HOME_CELL]
        self.times: list[float] = [0.0]
        self.left_wh = energy.full_wh
        self.lowest_wh = energy.full_wh
        self.used_wh = 0.0
        self.flights = 1
        self.ground_s = 0.0

    def run(self, rng: np.random.Generator) -> tuple[FlightLog, EnduranceStats]:
        planner, energy, scenario = self.planner, self.energy, self.scenario
        n_cells, last_round = scenario.grid.n_cells, scenario.n_rounds
        planner.reset(scenario.grid, START_CELL, rng)
        tell_mission_end(planner, scenario.horizon_s)
        if self.steers:
            planner.set_vehicle(energy)  # type: ignore[attr-defined]
        self._hand_over(HOME_CELL, 0.0, learn=True)
        cell, k, heading, decisions = HOME_CELL, 0, None, 0
        resume: int | None = None  # the leg a return interrupted, flown after take-off
        while True:
            now = k * self.round_s
            if resume is not None:
                target, resume = resume, None
            else:
                target = self._decide(cell, now, heading)
                decisions += 1
                lands = self.steers and target == LAND
                if not (type(target) is int and 0 <= target < n_cells) and not lands:
                    target = _checked_cell(target, n_cells, planner)
            if target != LAND and not energy.affordable(self.left_wh, cell, target, heading):
                if cell == HOME_CELL and self.left_wh >= energy.full_wh:
                    raise RuntimeError(f"cell {target} out of reach on a full battery")
                resume = None if self.steers else target
                target = LAND
            if target == LAND:
                k = self._return_and_swap(cell, k, heading, last_round)
                if k is None:
                    break
                cell, heading = HOME_CELL, None
                continue
            cost, rounds, after = energy.visit_cost(cell, target, heading)
            seconds = energy.leg(cell, target, heading)[0]
            k_arrive = k + rounds
            self._spend(cost)
            self.cells += (target, target)
            self.times += (now + seconds, k_arrive * self.round_s)
            if k_arrive > last_round:
                break
            self._hand_over(target, k_arrive * self.round_s, learn=True)
            cell, k, heading = target, k_arrive, after
        return self._log(decisions), EnduranceStats(self.flights, self.ground_s, self.used_wh, self.lowest_wh)

    def _decide(self, cell: int, now: float, heading: float | None) -> int:
        if self.steers:
            return self.planner.decide_on_battery(cell, now, self.left_wh, heading)  # type: ignore[attr-defined]
        return self.planner.decide(cell, now)

    def _return_and_swap(self, cell: int, k: int, heading: float | None, last_round: int) -> int | None:
        """Fly home from round `k`'s end, land, turn around, take off: the round of the
        take-off (at least the next one), or None when the mission ends first."""
        energy, horizon = self.energy, self.scenario.horizon_s
        seconds, landed, k_off = swap_times(energy, cell, heading, k)
        self._spend(energy.leg_wh(seconds, 0.0))
        self.cells += (HOME_CELL,)
        self.times += (landed,)
        if landed > horizon:
            return None
        self._hand_over(HOME_CELL, landed, learn=self.steers)
        off = k_off * self.round_s
        self.cells += (HOME_CELL,)
        if k_off > last_round:
            self.times += (horizon,)
            self.ground_s += horizon - landed
            return None
        self.times += (off,)
        self.ground_s += off - landed
        self.left_wh = energy.full_wh
        self.flights += 1
        self._hand_over(HOME_CELL, off, learn=self.steers)
        return k_off

    def _spend(self, wh: float) -> None:
        self.left_wh -= wh
        self.used_wh += wh
        self.lowest_wh = min(self.lowest_wh, self.left_wh)

    def _hand_over(self, cell: int, at_s: float, learn: bool) -> None:
        visit = self.heads.handover(cell, at_s)
        self.visits.append(visit)
        if learn:
            self.planner.learn(visit)

    def _log(self, decisions: int) -> FlightLog:
        path_cells = np.array(self.cells, dtype=np.int64)
        centres = self.scenario.grid.centres[path_cells]
        return FlightLog(self.visits, np.array(self.times), centres[:, 0].copy(), centres[:, 1].copy(),
                         path_cells, decisions)
