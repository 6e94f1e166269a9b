"""`collectable.unavoidable_misses`: the events no flight can collect, on instances counted by
hand, and never more than any planner or the optimum misses."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sim_kit import row_of_three, tiny_world, walking_world

from uavmon.planners import planner_names
from uavmon.sim.batch import run_once
from uavmon.sim.collectable import first_rounds, unavoidable_misses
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


def fewest_misses(world) -> int:
    """Every flight from cell 0 (independent of the search): the fewest events left behind."""
    legs, n_cells, n = world.leg_rounds, world.grid.n_cells, world.n_rounds
    happened = world.events.t_s <= world.horizon_s
    first = first_rounds(world.events.t_s[happened], world.params.round_s)
    cells = world.events.cell[happened]

    def misses(last: tuple[int, ...]) -> int:
        return sum(int(((cells == c) & (first > last[c])).sum()) for c in range(n_cells))

    def fewest(cell: int, at: int, last: tuple[int, ...]) -> int:
        out = misses(last)
        for j in range(n_cells):
            arrive = at + legs[cell][j]
            if arrive <= n:
                out = min(out, fewest(j, arrive, (*last[:j], arrive, *last[j + 1:])))
        return out

    return fewest(0, 0, (0, *[-1] * (n_cells - 1)))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rows=st.lists(st.tuples(st.integers(0, 5), st.integers(0, 6), st.integers(0, 3)), min_size=1,
                     max_size=14), rounds=st.integers(1, 6))
def test_never_more_than_the_fewest_any_flight_misses(rows, rounds):
    world = tiny_world(rows, rounds)
    assert unavoidable_misses(world) <= fewest_misses(world)


def test_on_a_small_world_it_is_the_fewest_any_flight_misses():
    # every cell busy near the end: only one can be left last, the others a round or two before
    rows = [(a, m, a % 4) for a in range(8) for m in (3, 4, 5)]
    world = tiny_world(rows, 5)
    assert unavoidable_misses(world) == fewest_misses(world) > 0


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


def test_a_search_cut_short_still_gives_a_bound():
    rows = [(a, m, a % 4) for a in range(8) for m in (3, 4, 5)]
    world = tiny_world(rows, 5)
    full = unavoidable_misses(world)
    assert 0 < unavoidable_misses(world, max_nodes=1) < full  # the roots alone: the last leg only
