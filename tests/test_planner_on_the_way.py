"""Stops on the way (`on_the_way`): a move passes through the cells on its line that cost
nothing more (or what the planner spares), each the one expected to hold most."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from tests.sim_kit import tracks
from tests.test_planner_rendezvous import animals_that_stay
from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.travel import leg_rounds
from uavmon.planners.on_the_way import stops_on_the_way
from uavmon.planners.rendezvous import RendezvousPlanner, RendezvousSettings
from uavmon.sim.batch import run_seed
from uavmon.sim.engine import fly
from uavmon.sim.scenario import prepare_scenario


def legs_of(rows: int, cols: int, side_m: float = 10000.0) -> np.ndarray:
    """Leg seconds of a grid of 10-km cells at the default speed and round (whole rounds)."""
    params = ModelParams(area_w_m=cols * side_m, area_h_m=rows * side_m, rows=rows, cols=cols)
    grid = Grid(rows, cols, params.area_w_m, params.area_h_m)
    return leg_rounds(grid, params).astype(float) * params.round_s


def test_a_row_is_flown_through_every_cell_worth_a_stop_in_order():
    legs = legs_of(1, 5)
    assert stops_on_the_way(legs, 0, 4, 0.0, np.ones(5)) == [1, 2, 3]
    assert stops_on_the_way(legs, 4, 0, 0.0, np.ones(5)) == [3, 2, 1]
    assert stops_on_the_way(legs, 0, 4, 0.0, np.array([1.0, 1.0, 0.0, 1.0, 1.0])) == [1, 3]  # nothing at 2
    assert stops_on_the_way(legs, 0, 4, -1.0, np.ones(5)) == []  # no stops at all
    assert stops_on_the_way(legs, 0, 1, 0.0, np.ones(5)) == []  # a neighbour: nothing between


def test_a_detour_is_made_only_with_time_to_spare_and_for_the_cell_worth_most():
    legs = legs_of(3, 3)  # 0 1 2 / 3 4 5 / 6 7 8
    worth = np.ones(9)
    assert stops_on_the_way(legs, 0, 8, 0.0, worth) == []  # the diagonal's centre costs a round (rounding)
    assert stops_on_the_way(legs, 0, 8, 60.0, worth) == [4]
    detour = float(legs[0, 1] + legs[1, 8] - legs[0, 8])
    assert detour > 0
    worth[1] = 5.0
    assert stops_on_the_way(legs, 0, 8, detour - 1.0, worth) == [4]
    stops = stops_on_the_way(legs, 0, 8, detour, worth)
    assert stops[0] == 1 and sum(legs[a, b] for a, b in pairwise([0, *stops, 8])) <= legs[0, 8] + detour


def test_the_two_stayers_are_met_through_the_middle_cell():
    params = ModelParams(area_w_m=45000.0, area_h_m=15000.0, rows=1, cols=3)
    world = prepare_scenario(tracks(animals_that_stay(30.0)), params, 12.0)

    def cells_flown(via_rounds: int) -> list[int]:
        """The cells visited before the last 2 h (the final sweep's route is harvest's, as it is)."""
        log = fly(world, RendezvousPlanner(params, RendezvousSettings(via_rounds=via_rounds)), run_seed(0, 0))
        return [v.cell for v in log.visits if v.arrival_s < world.horizon_s - 2 * 3600.0]

    through, direct = cells_flown(1), cells_flown(-1)
    jumps = [(a, b) for a, b in pairwise(through) if abs(a - b) == 2]
    assert 2 in direct and any(abs(a - b) == 2 for a, b in pairwise(direct))  # it flies end to end
    assert not jumps and through.count(1) > direct.count(1)


@pytest.mark.parametrize("spare", [0.0, 600.0])
def test_stops_never_make_the_path_longer_than_spared(spare):
    rng = np.random.default_rng(7)
    legs = legs_of(5, 5)
    for _ in range(50):
        a, b = (int(x) for x in rng.choice(25, size=2, replace=False))
        stops = stops_on_the_way(legs, a, b, spare, rng.random(25))
        path = [a, *stops, b]
        assert len(set(path)) == len(path)
        assert sum(legs[x, y] for x, y in pairwise(path)) <= legs[a, b] + spare + 1e-9


def test_the_cheapest_stop_known_in_advance_is_the_one_the_search_finds():
    from uavmon.planners.on_the_way import StopsOnTheWay

    legs = legs_of(4, 4)
    known = StopsOnTheWay(legs)
    for a in range(16):
        for b in range(16):
            if a == b:
                continue
            extra = [legs[a, c] + legs[c, b] - legs[a, b] for c in range(16) if c not in (a, b)]
            assert known.cheapest(a)[b] == pytest.approx(min(extra))
            for spare in (0.0, 60.0, 600.0):
                want = stops_on_the_way(legs, a, b, spare, np.ones(16))
                assert known.stops(a, b, spare, lambda: np.ones(16)) == want
