"""`collectable.unavoidable_misses`: the events no flight can collect, on instances counted by
hand, and never more than any planner or the optimum misses."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sim_kit import row_of_three, walking_world

from uavmon.planners import planner_names
from uavmon.sim.batch import run_once
from uavmon.sim.collectable import unavoidable_misses
from uavmon.sim.references import clairvoyant_once, optimum_once


def test_two_end_cells_busy_in_the_last_round_cost_one_of_them():
    # 5 rounds; an animal shows up in each end cell in round 5: whichever is left last, the
    # other was left two rounds before (or never reached). Nothing is forced otherwise.
    world = row_of_three([(0, 4.5, -1000.0, 0.0), (1, 4.5, 1000.0, 0.0), (2, 1.0, 0.0, 0.0)], 5 / 60)
    assert world.events.t_s.size == 3 and unavoidable_misses(world) == 1


def test_the_cell_left_second_to_last_counts_too():
    # The middle cell's event comes in round 5 as well: the last cell is one of three, and of the
    # other two one at least is left a round or more before: 2 events cannot be collected.
    world = row_of_three([(0, 4.5, -1000.0, 0.0), (1, 4.5, 1000.0, 0.0), (2, 4.5, 0.0, 0.0)], 5 / 60)
    assert unavoidable_misses(world) == 2


def test_events_every_flight_can_reach_are_not_counted():
    world = row_of_three([(0, 1.0, -1000.0, 0.0), (1, 2.0, 1000.0, 0.0)], 5 / 60)
    assert unavoidable_misses(world) == 0


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), n=st.integers(1, 3), hours=st.sampled_from([1.5, 2.0, 3.0]),
       animals=st.integers(1, 5))
def test_no_flight_misses_fewer(seed, n, hours, animals):
    world = walking_world(seed, n, hours, animals, dt_stay_s=300.0)
    bound = unavoidable_misses(world)
    runs = [run_once(world, name, seed, 0) for name in planner_names()]
    runs += [clairvoyant_once(world, seed, 0), optimum_once(world)[0]]
    for m in runs:
        assert bound <= m.events_generated - m.events_collected
