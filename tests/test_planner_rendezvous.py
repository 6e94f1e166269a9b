"""`rendezvous`: the predicted stay sightings (`stay_phases`) and the planner that meets them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.sim_kit import tracks
from uavmon.model.params import ModelParams
from uavmon.planners import make_planner, planner_is_deterministic
from uavmon.planners.base import Visit
from uavmon.planners.rendezvous import RendezvousPlanner
from uavmon.planners.stay_phases import StayPhases
from uavmon.sim.batch import fly_planner, run_seed
from uavmon.sim.engine import fly
from uavmon.sim.scenario import prepare_scenario

HOUR = 3600.0


def seen(cell: int, at_s: float, *times_s: float, ir: float = 10.0) -> Visit:
    return Visit(cell, at_s, np.array(times_s, dtype=float), np.full(len(times_s), ir))


def phases(n: int = 3) -> StayPhases:
    return StayPhases(n, HOUR, 0.02 / 60.0, lateness_s=600.0, stay_prior=0.8)


def test_a_sighting_predicts_the_next_one_a_stay_period_later():
    p = phases()
    p.observe(seen(1, 700.0, 100.0, ir=7.0))
    assert p.due[1] == [(100.0 + HOUR, 7.0)] and p.cells_due == {1}
    share = p.stay_share
    p.observe(seen(1, 100.0 + HOUR + 400.0, 100.0 + HOUR + 300.0))  # came 5 min late: fulfilled
    assert p.due[1] == [(100.0 + 2 * HOUR + 300.0, 10.0)]
    assert p.stay_share > share


def test_a_prediction_that_did_not_come_is_dropped_and_lowers_the_stay_share():
    p = phases()
    p.observe(seen(2, 200.0, 100.0))
    share = p.stay_share
    p.observe(seen(2, 100.0 + HOUR + 600.0 + 61.0))  # past its window, nothing handed over
    assert p.due[2] == [] and p.cells_due == set()
    assert p.stay_share < share
    assert math.isinf(p.next_departure_s(0, 2 * HOUR, [[60.0] * 3] * 3))  # nothing left to leave for


def test_the_best_rendezvous_meets_the_sighting_on_time_and_waits_only_when_it_pays():
    p = phases()
    legs = [[60.0, 600.0, 1200.0], [600.0, 60.0, 600.0], [1200.0, 600.0, 60.0]]
    p.observe(seen(2, 50.0, 0.0))  # due at cell 2 at 1 h
    now = HOUR - 1200.0  # at cell 0: the 20-min leg arrives as it is due
    meet = p.best(0, now, legs, 60.0, wait_max_s=1800.0)
    assert meet is not None and meet.cell == 2
    assert meet.end_s == pytest.approx(HOUR)  # due on arrival: no wait
    assert meet.value == pytest.approx(p.stay_share * 10.0)  # on time: its whole IR, as likely as a stay
    late = p.best(0, HOUR, legs, 60.0, wait_max_s=1800.0)  # 20 min late: worth less
    assert late is not None and late.value == pytest.approx(p.stay_share * 10.0 * math.exp(-0.02 * (20 - 5)))
    early = p.best(0, HOUR - 1500.0, legs, 60.0, wait_max_s=1800.0)  # 5 min early: hover until it surely came
    assert early is not None and early.end_s == pytest.approx(HOUR + p.lateness_s)
    assert early.awaits_s == pytest.approx(HOUR)
    assert p.best(0, HOUR - 4000.0, legs, 60.0, wait_max_s=1800.0) is None  # too early to wait for


def test_the_departure_to_wait_for_is_the_next_one_still_on_time():
    """A sighting that can no longer be met on time sets no departure in the past (which held
    the UAV to a decision every round): the next one that can be met does."""
    p = phases()
    legs = [[60.0, 600.0, 1200.0], [600.0, 60.0, 600.0], [1200.0, 600.0, 60.0]]
    p.observe(seen(1, 50.0, 0.0))  # due at cell 1 at 1 h, a 10-min leg from cell 0
    p.observe(seen(2, 50.0, 1800.0))  # due at cell 2 at 1.5 h, a 20-min leg from cell 0
    assert p.next_departure_s(0, HOUR - 900.0, legs) == pytest.approx(HOUR - 600.0)
    assert p.next_departure_s(0, HOUR - 300.0, legs) == pytest.approx(1.5 * HOUR - 1200.0)


def animals_that_stay(offset_min: float) -> list[tuple[int, float, float, float]]:
    """Two animals that never move, at the two ends of a row of three 15-km cells (15-min legs),
    fixed every 5 min: each makes a sighting an hour, the second `offset_min` after the first."""
    first = [(0, float(t), -15000.0, 0.0) for t in range(0, 720, 5)]
    second = [(1, float(t), 15000.0, 0.0) for t in np.arange(offset_min, 720, 5)]
    return sorted(first + second, key=lambda r: (r[1], r[0]))


@pytest.fixture(scope="module")
def two_stayers():
    params = ModelParams(area_w_m=45000.0, area_h_m=15000.0, rows=1, cols=3)
    return prepare_scenario(tracks(animals_that_stay(30.0)), params, 12.0)


def test_it_meets_two_animals_in_turn_where_harvest_waits_with_one(two_stayers):
    assert planner_is_deterministic("rendezvous")
    rendezvous = fly_planner(two_stayers, make_planner("rendezvous", two_stayers.params), 0, 0)
    harvest = fly_planner(two_stayers, make_planner("harvest", two_stayers.params), 0, 0)
    assert rendezvous.events_collected == rendezvous.events_generated == harvest.events_collected
    assert rendezvous.voi_total > 1.4 * harvest.voi_total
    assert np.median(rendezvous.delays_min) < np.median(harvest.delays_min)


def test_the_same_flight_whatever_the_seed_and_it_remembers_what_harvest_does(two_stayers):
    def visits(seed: int):
        log = fly(two_stayers, RendezvousPlanner(two_stayers.params), run_seed(seed, 3))
        return [(v.cell, v.arrival_s, v.n_events) for v in log.visits]

    assert visits(1) == visits(2)
    planner = RendezvousPlanner(two_stayers.params)
    fly(two_stayers, planner, run_seed(0, 0))
    assert planner.overrides > 0  # it did more than harvest's plans
    day1 = planner.knowledge()
    assert day1.missions == 1 and day1.events.sum() == two_stayers.events.ir.size
    again = RendezvousPlanner(two_stayers.params)
    again.remember(day1)
    fly(two_stayers, again, run_seed(0, 0))
    assert again.knowledge().missions == 2


def test_a_rolled_prediction_waits_for_the_animals_next_sighting():
    legs = [[60.0, 600.0, 1200.0], [600.0, 60.0, 600.0], [1200.0, 600.0, 60.0]]
    now = 2 * HOUR - 1500.0  # arrives at cell 2 five minutes before the second window's sighting
    plain, rolled = phases(), StayPhases(3, HOUR, 0.02 / 60.0, lateness_s=600.0, stay_prior=0.8, roll=True)
    for p in (plain, rolled):
        p.observe(seen(2, 50.0, 0.0))  # due at 1 h, not fetched
    stale = plain.best(0, now, legs, 60.0, wait_max_s=1800.0)
    assert stale is not None and math.isinf(stale.awaits_s)  # only the stale sighting, 55 min late
    meet = rolled.best(0, now, legs, 60.0, wait_max_s=1800.0)
    q = rolled.stay_share
    assert meet is not None and meet.awaits_s == pytest.approx(2 * HOUR)  # the next one, if it stayed
    assert meet.value == pytest.approx(stale.value + q * q * 10.0)
    assert math.isfinite(rolled.next_departure_s(0, now, legs))
