"""The offline optimum and the relaxation bound: exact on flights known by hand, the same VoI as
the simulator when replayed, equal to an exhaustive search, and never beaten."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sim_kit import random_walk_tracks, row_of_three, small_params, tiny_world, tracks, walking_world

from uavmon.model.params import ModelParams
from uavmon.planners import planner_names
from uavmon.sim.batch import run_once
from uavmon.sim.optimum import TooLarge, solve_optimum, useful_moves
from uavmon.sim.references import clairvoyant_once, optimum_once, voi_bound
from uavmon.sim.relaxation import relaxation_bound
from uavmon.sim.scenario import Scenario, prepare_scenario

B = 0.02  # VoI decay per minute (Table 1)


def test_hovering_where_the_events_are_takes_each_one_as_early_as_any_flight_can():
    # An animal appears in the far cell at t = 0 and stays (an event every 10 min, on round ends);
    # nothing anywhere else. No flight is there before round 2; hovering takes the rest at once.
    fixes = [(0, m, 1000.0, 0.0) for m in range(0, 31, 10)]
    world = row_of_three(fixes, hours=0.5, dt_stay_s=600.0)
    found = solve_optimum(world)
    assert found.voi == pytest.approx(10 * math.exp(-2 * B) + 3 * 10.0, rel=1e-12)
    assert (2, 2) in found.handovers  # there at round 2 (by way of the middle cell: no slower)


def test_the_optimum_waits_for_a_sure_event_before_flying_to_the_bigger_buffer():
    # Three animals appear in the far cell at t = 0; one in the start cell at t = 0 and another
    # there at t = 1 min; the mission lasts 3 rounds. Hovering one round first, then flying
    # (arriving at round 3) gives 10 + 10 + 30·e^(−3B); flying at once gives 10 + 30·e^(−2B),
    # and the second start-cell event is then lost (the UAV cannot be back by round 3).
    fixes = [(0, 0, 1000.0, 0.0), (1, 0, 1000.0, 0.0), (2, 0, 1000.0, 0.0),
             (3, 0, -1000.0, 0.0), (4, 1, -1000.0, 0.0)]
    world = row_of_three(fixes, hours=3 / 60)
    found = solve_optimum(world)
    assert found.voi == pytest.approx(20 + 30 * math.exp(-3 * B), rel=1e-12)
    assert found.handovers == [(0, 0), (0, 1), (1, 2), (2, 3)]  # 0 → 2 by way of 1 takes no longer
    metrics, solved = optimum_once(world)
    assert metrics.voi_total == pytest.approx(found.voi, rel=1e-12)
    assert solved["states"] >= 3


def test_a_move_a_stop_makes_free_is_not_a_decision():
    params = ModelParams(area_w_m=3000.0, area_h_m=1000.0, rows=1, cols=3)
    world = prepare_scenario(tracks([(0, 0, 0.0, 0.0)]), params, 0.1)
    legs = np.array(world.leg_rounds)
    assert legs[0, 2] == legs[0, 1] + legs[1, 2] == 2
    assert useful_moves(legs) == [[0, 1], [1, 0, 2], [2, 1]]


@pytest.fixture(scope="module")
def walkers() -> Scenario:
    # 3 x 3 cells of 2 km (legs of 2-3 rounds), 4 animals for 4 h, an event every 20 min of a stay.
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    return prepare_scenario(random_walk_tracks(np.random.default_rng(21), n_animals=4, hours=4.0,
                                               side_m=6000.0), params, hours=4.0)


def test_the_optimal_flight_collects_in_the_simulator_what_it_was_solved_for(walkers):
    found = solve_optimum(walkers)
    metrics, _ = optimum_once(walkers)
    assert metrics.voi_total == pytest.approx(found.voi, rel=1e-9)
    clairvoyant = clairvoyant_once(walkers, 0, 0).voi_total
    bound = relaxation_bound(walkers, lower=found.voi).voi
    assert clairvoyant <= found.voi + 1e-9 <= bound + 2e-9 <= voi_bound(walkers) + 3e-9
    for name in planner_names():
        assert run_once(walkers, name, 0, 0).voi_total <= found.voi + 1e-9, name


def test_an_instance_past_the_state_limit_is_refused(walkers):
    with pytest.raises(TooLarge, match="more than 10 states"):
        solve_optimum(walkers, max_states=10)


def exhaustive_best(world: Scenario) -> float:
    """Every decision sequence, the VoI counted from the raw events (independent of the DP)."""
    legs = world.leg_rounds
    n_cells, n_rounds, round_s = world.grid.n_cells, world.n_rounds, world.params.round_s
    ev = world.events
    per_cell = [(ev.t_s[ev.cell == c], ev.ir[ev.cell == c]) for c in range(n_cells)]

    def take(cell: int, since_s: float, at_round: int) -> float:
        t, ir = per_cell[cell]
        now = at_round * round_s
        sel = (t > since_s) & (t <= now)
        return float(np.sum(ir[sel] * np.exp(-B * (now - t[sel]) / 60.0)))

    def best(cell: int, at_round: int, last: tuple[float, ...]) -> float:
        out = 0.0
        for j in range(n_cells):
            arrive = at_round + legs[cell][j]
            if arrive > n_rounds:
                continue
            gain = take(j, last[j], arrive)
            nxt = (*last[:j], arrive * round_s, *last[j + 1:])
            out = max(out, gain + best(j, arrive, nxt))
        return out

    last = tuple([-math.inf] * n_cells)
    first = take(0, -math.inf, 0)
    return first + best(0, 0, (*last[:0], 0.0, *last[1:]))


# 2 x 2 cells of 1 km (legs of 1 round, 2 across the diagonal), up to 7 rounds, events anywhere.
fix_rows = st.lists(st.tuples(st.integers(0, 3), st.integers(0, 7), st.integers(0, 3)), min_size=1,
                    max_size=10)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rows=fix_rows, rounds=st.integers(1, 7))
def test_the_optimum_equals_an_exhaustive_search(rows, rounds):
    world = tiny_world(rows, rounds)
    assert solve_optimum(world).voi == pytest.approx(exhaustive_best(world), rel=1e-12, abs=1e-12)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), n=st.integers(1, 3), hours=st.sampled_from([1.5, 2.0, 3.0]),
       animals=st.integers(1, 4))
def test_the_upper_bound_is_never_below_the_optimum_or_any_planner(seed, n, hours, animals):
    world = walking_world(seed, n, hours, animals, dt_stay_s=600.0)
    optimum = solve_optimum(world).voi
    windows_only = relaxation_bound(world, iterations=20, per_round_max=0)
    bound = relaxation_bound(world, iterations=20).voi  # the lower of both relaxations
    assert optimum <= windows_only.voi + 1e-9 * max(1.0, windows_only.voi)
    assert optimum <= bound + 1e-9 * max(1.0, bound) and bound <= windows_only.voi
    assert bound <= voi_bound(world) + 1e-9 * max(1.0, bound)
    for name in planner_names():
        assert run_once(world, name, seed, 0).voi_total <= bound + 1e-9 * max(1.0, bound), name
