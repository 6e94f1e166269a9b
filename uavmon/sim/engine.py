"""One run of one planner, stepped from decision to decision rather than round by round.

The run, exactly:
- t = 0: the planner is reset and told when the mission ends (`tell_mission_end`; only
  planners that ask for it hear it). The UAV is at the start cell's centre. Its cluster
  head hands over what it holds (events at t ≤ 0; with aligned starts the animals' first
  fixes). That handover is the run's first `Visit`; planners see it through `learn` like
  any other, but no decision led to it (the MDP makes no Q update for it).
- At each arrival (and at t = 0) the planner decides the next cell. The UAV flies there
  in a straight line at its fixed speed and hovers until the end of the round in which it
  got there (`Scenario.leg_rounds`; a stay hovers for one round). At that round's end the
  head of the target cell hands over everything buffered up to that instant, and the
  planner learns from it.
- End: an arrival exactly at the horizon still collects; a leg that would land after the
  horizon collects nothing, but its straight line stays in the path (the UAV is really
  flying it, and can still meet animals on the way until the horizon).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavmon.model.grid import START_CELL
from uavmon.planners.base import HoversAhead, Planner, Visit, tell_mission_end
from uavmon.sim.heads import ClusterHeads
from uavmon.sim.scenario import Scenario


@dataclass
class FlightLog:
    """What one run did: its handovers and the UAV's time-stamped path (cell centres)."""

    visits: list[Visit]
    path_t_s: np.ndarray  # non-decreasing; linear motion between points
    path_x_m: np.ndarray
    path_y_m: np.ndarray
    path_cells: np.ndarray  # the cell at each path point
    decisions: int


def fly(scenario: Scenario, planner: Planner, rng: np.random.Generator) -> FlightLog:
    """Fly `planner` over `scenario` until the horizon; deterministic given `rng`."""
    grid = scenario.grid
    n_cells = grid.n_cells
    legs = scenario.leg_rounds
    flight_s = scenario.leg_flight_s
    round_s = scenario.params.round_s
    last_round = scenario.n_rounds
    heads = ClusterHeads(scenario)
    handover, decide, learn = heads.handover, planner.decide, planner.learn
    take_hover = planner.take_hover if isinstance(planner, HoversAhead) else None

    planner.reset(grid, START_CELL, rng)
    tell_mission_end(planner, scenario.horizon_s)
    first = handover(START_CELL, 0.0)
    learn(first)
    visits = [first]
    # Path: the start, then per leg the instant the UAV reaches the target centre and the
    # round's end when it hands over (the same place: it hovers in between).
    cells, times = [START_CELL], [0.0]
    cell, k, decisions = START_CELL, 0, 0
    while True:
        now = k * round_s
        target = decide(cell, now)
        decisions += 1
        if not (type(target) is int and 0 <= target < n_cells):
            target = _checked_cell(target, n_cells, planner)
        k_arrive = k + legs[cell][target]
        cells += (target, target)
        times += (now + flight_s[cell][target], k_arrive * round_s)
        if k_arrive > last_round:
            break
        ahead = take_hover() if take_hover is not None and target == cell else 0
        if ahead <= 0:
            visit = handover(target, k_arrive * round_s)
            visits.append(visit)
            learn(visit)
            cell, k = target, k_arrive
            continue
        # A hover the planner holds for `ahead` more rounds: flown in one step, the same
        # visits and path as round by round (see `HoversAhead`).
        last = min(k_arrive + ahead, last_round)
        block = heads.hover(cell, k_arrive, last, round_s)
        visits += block
        for visit in block[:-1]:
            if len(visit.event_times_s):
                learn(visit)
        learn(block[-1])
        past = k_arrive + ahead > last_round  # still holding at the horizon: one more stay, landing past it
        stay_s = flight_s[cell][cell]
        for r in range(k_arrive, last + past):
            cells += (cell, cell)
            times += (r * round_s + stay_s, (r + 1) * round_s)
        decisions += last + past - k_arrive
        if past:
            break
        k = last

    path_cells = np.array(cells, dtype=np.int64)
    centres = grid.centres[path_cells]
    return FlightLog(visits, np.array(times), centres[:, 0].copy(), centres[:, 1].copy(), path_cells,
                     decisions)


def _checked_cell(target: object, n_cells: int, planner: Planner) -> int:
    """Accept integer-like cells from user planners (numpy ints); reject anything else."""
    try:
        cell = int(target)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        raise ValueError(f"planner {planner.name!r} returned {target!r}, not a cell index") from None
    if cell != target or not 0 <= cell < n_cells:
        raise ValueError(f"planner {planner.name!r} returned cell {target!r}, outside 0..{n_cells - 1}")
    return cell
