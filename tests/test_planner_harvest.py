"""`harvest`: deterministic (one run stands for all), collects nearly every event on real
tracks, remembers across missions, and a sweep flies it once per cell."""

from __future__ import annotations

import numpy as np
import pytest

from tools.shared_data import DATASETS
from uavmon.planners import make_planner, planner_is_deterministic
from uavmon.planners.harvest import HarvestPlanner
from uavmon.sim.batch import fly_planner, run_planner, run_seed
from uavmon.sim.engine import fly
from uavmon.sim.scenario_options import ScenarioOptions, build_scenario


@pytest.fixture(scope="module")
def coati():
    """The real coati tracks on a 3x3 grid over 100 km, their whole span (486 events)."""
    return build_scenario(ScenarioOptions(dataset=str(DATASETS / "coati.csv"), rows=3, cols=3))


@pytest.fixture(scope="module")
def zebra_day():
    return build_scenario(ScenarioOptions(dataset="zebra:days=1", rows=4, cols=4, hours=12.0, area_w_km=30.0,
                                          area_h_km=30.0, seed=3))


def flight(scenario, seed: int):
    log = fly(scenario, make_planner("harvest", scenario.params), run_seed(seed, 7))
    return [(v.cell, v.arrival_s, v.n_events) for v in log.visits]


def test_the_same_visits_whatever_the_seed(zebra_day):
    assert flight(zebra_day, 1) == flight(zebra_day, 1) == flight(zebra_day, 2)
    assert len({cell for cell, _, _ in flight(zebra_day, 1)}) > 1


def test_deterministic_planners_fly_once_for_all_runs(zebra_day):
    names = ("harvest", "freshness", "tsp", "mdp", "greedy", "random")
    assert [planner_is_deterministic(p) for p in names] == [True, True, True, False, False, False]
    once = run_planner(zebra_day, "harvest", 3, seed=0)
    assert once[0] is once[1] is once[2]
    mdp = run_planner(zebra_day, "mdp", 3, seed=0)
    assert len({m.voi_total for m in mdp}) > 1  # MDP draws: its runs differ


def test_it_collects_nearly_every_event_on_real_tracks_and_sooner_than_mdp(coati):
    harvest = fly_planner(coati, make_planner("harvest", coati.params), 0, 0)
    assert harvest.events_collected >= 0.99 * harvest.events_generated
    mdp = np.concatenate([m.delays_min for m in run_planner(coati, "mdp", 3, seed=0)])
    assert np.median(harvest.delays_min) < np.median(mdp)


def test_knowledge_adds_up_over_missions(zebra_day):
    first = HarvestPlanner(zebra_day.params)
    fly(zebra_day, first, run_seed(0, 0))
    day1 = first.knowledge()
    assert day1.missions == 1 and day1.events.sum() > 0
    second = HarvestPlanner(zebra_day.params)
    second.remember(day1)
    fly(zebra_day, second, run_seed(0, 0))
    day2 = second.knowledge()
    assert day2.missions == 2
    assert np.all(day2.exposure_s >= day1.exposure_s) and day2.events.sum() > day1.events.sum()
