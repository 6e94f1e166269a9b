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


def brute_force_scores(planner: HarvestPlanner, cell: int, now_s: float) -> dict[tuple[int, ...], float]:
    """Every plan (A)-(D) of `HarvestPlanner.plan`, scored cell by cell from its definition: the
    VoI it collects in the window plus `residual_weight` × what is still buffered at its end."""
    s, p = planner.settings, planner.params
    b, f, keep, rw = planner._b, planner._f, planner._keep, s.residual_weight
    rho = planner._rho  # the rates it planned with (recomputed on news or every `rate_refresh_min`)
    age = now_s - planner.rates.last_visit_s
    legs = planner.legs_s
    end = max(min(now_s + s.window_min * 60.0, planner.mission_end_s), now_s + p.round_s)

    def held(j: int, x: float) -> float:  # what head j gathers in x seconds from empty
        return float(rho[j] * ((1 - f) / b * (1 - np.exp(-b * x)) + f * x))

    untouched = [held(j, age[j] + end - now_s) for j in range(len(rho))]
    others = sum(untouched) - untouched[cell]
    hover = rho * keep
    scores = {(cell,): float(hover[cell]) * (end - now_s) + rw * others}
    go = {}
    for j in range(len(rho)):
        arrive = now_s + legs[cell, j]
        if j == cell or arrive > end:
            continue
        at_j = held(j, age[j] + arrive - now_s)
        rest = others - untouched[j]
        go[j] = at_j + hover[j] * (end - arrive) + rw * (rest + held(cell, end - now_s))
        if arrive + legs[j, cell] <= end:
            back = end - arrive - legs[j, cell]
            scores[(j, cell)] = (at_j + held(cell, 2 * legs[cell, j]) + hover[cell] * back
                                 + rw * (rest + held(j, end - arrive)))
    scores.update({(j,): v for j, v in go.items()})
    top = sorted(go, key=lambda j: -go[j])[:s.breadth]
    for i in top:
        for j in top:
            a1 = now_s + legs[cell, i]
            a2 = a1 + legs[i, j]
            if i != j and a2 <= end:
                legs_gather = held(i, age[i] + a1 - now_s) + held(j, age[j] + a2 - now_s)
                legs_gather += hover[j] * (end - a2)
                scores[(i, j)] = legs_gather + rw * (others - untouched[i] - untouched[j] + held(i, end - a1)
                                                     + held(cell, end - now_s))
    return scores


def test_each_plan_is_the_best_of_its_plans_scored_one_by_one(zebra_day):
    """The closed forms over all cells at once choose what scoring every plan separately does."""
    planner = HarvestPlanner(zebra_day.params)
    checked = []

    class Checked:
        name = "harvest-checked"

        def reset(self, grid, start, rng):
            planner.reset(grid, start, rng)

        def set_mission_end(self, end_s):
            planner.set_mission_end(end_s)

        def learn(self, visit):
            planner.learn(visit)

        def decide(self, cell, now_s):
            if planner._hold == 0 and not planner._queue:
                chosen = tuple(planner.plan(cell, now_s))
                scores = brute_force_scores(planner, cell, now_s)
                best = max(scores.values())
                assert scores[chosen] >= best - 1e-9 * max(1.0, abs(best)), (now_s, chosen,
                                                                              max(scores, key=scores.get))
                checked.append(len(chosen))
            return planner.decide(cell, now_s)

    fly(zebra_day, Checked(), run_seed(0, 0))
    assert len(checked) > 30 and {1, 2} <= set(checked)
