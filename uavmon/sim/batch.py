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

from uavmon.model.vehicle import VehicleProfile
from uavmon.planners import Planner, make_planner, planner_is_deterministic
from uavmon.planners.knowledge import CellKnowledge, KeepsKnowledge
from uavmon.sim.endurance import fly_vehicle
from uavmon.sim.engine import fly
from uavmon.sim.metrics import RunMetrics, flight_metrics
from uavmon.sim.scenario import Scenario


def run_seed(seed: int, run_index: int) -> np.random.Generator:
    """The Generator of run `run_index` of a scenario seeded `seed`."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(run_index)]))


def run_once(scenario: Scenario, planner_name: str, seed: int, run_index: int,
             vehicle: VehicleProfile | None = None) -> RunMetrics:
    """One run: a fresh planner, its own Generator, the shared scenario; on `vehicle`'s
    battery if it has one (`sim.endurance`), else the paper's UAV."""
    return fly_planner(scenario, make_planner(planner_name, scenario.params), seed, run_index, vehicle)


def fly_planner(scenario: Scenario, planner: Planner, seed: int, run_index: int,
                vehicle: VehicleProfile | None = None) -> RunMetrics:
    """Run `run_index` of a planner already made (and perhaps given knowledge)."""
    return vehicle_metrics(scenario, planner, vehicle, run_seed(seed, run_index))


def vehicle_metrics(scenario: Scenario, planner: Planner, vehicle: VehicleProfile | None,
                    rng: np.random.Generator, own_returns: bool = True) -> RunMetrics:
    """The metrics of one flight of `planner` (the endurance figures when `vehicle` lands)."""
    if vehicle is None or not vehicle.limited:
        log, stats = fly(scenario, planner, rng), None
    else:
        log, stats = fly_vehicle(scenario, planner, vehicle, rng, own_returns)
    metrics = flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, scenario.tracks,
                             scenario.events, scenario.horizon_s, scenario.params, scenario.encounter_index)
    metrics.endurance = stats
    return metrics


def run_remembering(scenario: Scenario, planner_name: str, runs: int, seed: int,
                    memory: CellKnowledge | None,
                    vehicle: VehicleProfile | None = None) -> tuple[list[RunMetrics], KeepsKnowledge]:
    """Runs 0..runs-1, each starting from `memory` (None: from nothing), and the last run's
    planner, which knows what it learned (`knowledge.KeepsKnowledge.knowledge`)."""
    metrics: list[RunMetrics] = []
    once = planner_is_deterministic(planner_name)
    for k in range(1 if once else runs):
        planner = make_planner(planner_name, scenario.params)
        if not isinstance(planner, KeepsKnowledge):
            raise ValueError(f"planner {planner_name!r} keeps no knowledge")
        if memory is not None:
            planner.remember(memory)
        metrics.append(fly_planner(scenario, planner, seed, k, vehicle))
    return (metrics * runs if once else metrics), planner


def run_planner(scenario: Scenario, planner_name: str, runs: int, seed: int,
                vehicle: VehicleProfile | None = None) -> list[RunMetrics]:
    """Runs 0..runs-1 of one planner, in this process (a deterministic one is flown once)."""
    if planner_is_deterministic(planner_name):
        return [run_once(scenario, planner_name, seed, 0, vehicle)] * runs
    return [run_once(scenario, planner_name, seed, k, vehicle) for k in range(runs)]
