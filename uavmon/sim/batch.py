"""Runs of a scenario, each independent and seeded by a stable rule.

Run k of a scenario with seed s draws all its randomness from
`np.random.default_rng(np.random.SeedSequence([s, k]))`, whichever process runs it and
whichever other planners or runs are in the same invocation. Every planner of run k gets
its own Generator from that same seed (common random numbers across planners).

The scenario (tracks, events, grid) is the same in every run; only the Generator differs.
A planner that draws no random numbers (`planner_is_deterministic`) therefore flies the
same flight in every run: it is flown once, and that run stands for all of them.
"""

from __future__ import annotations

import numpy as np

from uavmon.planners import make_planner, planner_is_deterministic
from uavmon.sim.engine import fly
from uavmon.sim.metrics import RunMetrics, flight_metrics
from uavmon.sim.scenario import Scenario


def run_seed(seed: int, run_index: int) -> np.random.Generator:
    """The Generator of run `run_index` of a scenario seeded `seed`."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(run_index)]))


def run_once(scenario: Scenario, planner_name: str, seed: int, run_index: int) -> RunMetrics:
    """One run: a fresh planner, its own Generator, the shared scenario."""
    planner = make_planner(planner_name, scenario.params)
    log = fly(scenario, planner, run_seed(seed, run_index))
    return flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, scenario.tracks,
                          scenario.events, scenario.horizon_s, scenario.params, scenario.encounter_index)


def run_planner(scenario: Scenario, planner_name: str, runs: int, seed: int) -> list[RunMetrics]:
    """Runs 0..runs-1 of one planner, in this process (a deterministic one is flown once)."""
    if planner_is_deterministic(planner_name):
        return [run_once(scenario, planner_name, seed, 0)] * runs
    return [run_once(scenario, planner_name, seed, k) for k in range(runs)]
