"""The offline simulator's round rules, made into times a real vehicle can keep.

Offline (`uavmon.sim.engine`) a visit is a whole number of 60-s rounds: the UAV flies the
leg, hovers until its round ends, and at that instant the head hands over and the planner
decides. A real loop needs a little time after that instant: to hear the head's last offer,
to decide, and to get the next waypoint on board. So the vehicle stays at each cell for a
*decision margin* h after the round's end, and flies its legs fast enough to still reach the
next cell h before *that* round ends. With this the visits, their times and their contents
are the offline ones exactly, whatever h is, as long as the margin covers the loop's latency.

- Round end of visit k: V_k = rounds_k · round_s (flight seconds); the vehicle leaves the
  cell at V_k + h.
- Cruise speed: the smallest speed at which every leg i → j takes at most
  legs(i, j) · round_s − 2h, so the vehicle arrives at least h before V and can absorb a
  departure up to h late without losing a round.
- The margin is chosen from the vehicle's speedup (a wall-clock latency budget turned into
  vehicle seconds) and capped at a tenth of the shortest leg, so the cruise speed stays
  within 25 % of the model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavmon.errors import BadInput
from uavmon.sim.scenario import Scenario

LATENCY_BUDGET_WALL_S = 0.02  # wall time the loop may need from a round's end to the next item on board
MIN_MARGIN_S = 2.0  # vehicle seconds, even in real time
MAX_MARGIN_FRACTION = 0.1  # of the shortest leg's whole rounds
START_HOLD_MARGINS = 3.0  # the start cell's hold, in margins (see `FlightTiming.start_hold_s`)


@dataclass(frozen=True)
class FlightTiming:
    """How one flight keeps the offline rounds (see the module docstring)."""

    round_s: float
    margin_s: float  # h
    cruise_mps: float
    legs: list[list[int]]  # whole rounds of each leg, as offline
    n_rounds: int  # rounds within the horizon

    def round_end_s(self, rounds: int) -> float:
        return rounds * self.round_s

    def leg_s(self, distance_m: float) -> float:
        """Vehicle seconds in the air for a leg of `distance_m` at the cruise speed."""
        return distance_m / self.cruise_mps

    @property
    def start_hold_s(self) -> float:
        """The hold at the start cell: long enough that the epoch (t = 0) can be set h after
        the vehicle got there and the first decision still has its margin."""
        return START_HOLD_MARGINS * self.margin_s


def shortest_leg_s(scenario: Scenario) -> float:
    """Whole rounds, in seconds, of the scenario's shortest leg between two cells."""
    legs = np.array(scenario.leg_rounds, dtype=float)
    moving = scenario.grid.distances > 0
    round_s = scenario.params.round_s
    return float((legs[moving] * round_s).min()) if moving.any() else round_s


def fastest_speedup(scenario: Scenario) -> float:
    """The highest speedup at which every decision still gets its full wall-time budget."""
    return MAX_MARGIN_FRACTION * shortest_leg_s(scenario) / LATENCY_BUDGET_WALL_S


def margin_for(speedup: float, shortest_leg_s: float, budget_wall_s: float = LATENCY_BUDGET_WALL_S) -> float:
    """The decision margin h in vehicle seconds for a vehicle running `speedup` times real
    time, a decision needing `budget_wall_s` of wall time (`link_budget` for a measured link)."""
    wanted = max(MIN_MARGIN_S, speedup * budget_wall_s)
    return min(wanted, MAX_MARGIN_FRACTION * shortest_leg_s)


def plan_timing(scenario: Scenario, speedup: float, margin_s: float | None = None,
                budget_wall_s: float = LATENCY_BUDGET_WALL_S) -> FlightTiming:
    """The margin and cruise speed for `scenario` flown at `speedup` (margin given, or chosen
    for a decision that needs `budget_wall_s` of wall time)."""
    params = scenario.params
    legs = np.array(scenario.leg_rounds, dtype=float)
    distances = scenario.grid.distances
    moving = distances > 0
    round_s = params.round_s
    shortest = shortest_leg_s(scenario)
    if margin_s is None:
        margin_s = margin_for(speedup, shortest, budget_wall_s)
    if not (math.isfinite(margin_s) and margin_s > 0):
        raise BadInput(f"--margin: expected a positive number of seconds, got {margin_s!r}")
    if 2 * margin_s >= shortest:
        raise BadInput(f"--margin: {margin_s:g} s leaves no time to fly the shortest leg "
                       f"({shortest:g} s of rounds); at most {shortest / 2:g} s")
    if moving.any():
        cruise = float((distances[moving] / (legs[moving] * round_s - 2 * margin_s)).max())
    else:
        cruise = params.speed_mps
    return FlightTiming(round_s, float(margin_s), max(cruise, params.speed_mps), scenario.leg_rounds,
                        scenario.n_rounds)
