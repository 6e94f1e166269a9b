"""Greedy (highest last-seen IR next door, ties at random) and random (any cell, uniformly)."""

import numpy as np
from sim_kit import CHI2_999, chi_square, visit

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners import make_planner, parse_planner_list
from uavmon.planners.greedy import GreedyPlanner
from uavmon.planners.random_planner import RandomPlanner

GRID = Grid.square(3, 3000.0)  # cell 4 is the centre, its neighbours are all the others


def greedy(seed: int = 0) -> GreedyPlanner:
    p = GreedyPlanner(ModelParams(rows=3, cols=3))
    p.reset(GRID, 0, np.random.default_rng(seed))
    return p


def test_greedy_goes_to_the_highest_last_seen_neighbour():
    p = greedy()
    for cell, n in ((1, 2), (5, 4), (7, 1)):
        p.learn(visit(cell, 60.0, n))
    assert all(p.decide(4, 60.0) == 5 for _ in range(100))
    p.learn(visit(5, 120.0, 0))  # last seen empty: its old IR is forgotten
    assert p.last_seen(5) == 0.0
    assert p.decide(4, 120.0) == 1


def test_greedy_breaks_ties_at_random_among_the_best_only():
    p = greedy(seed=1)
    p.learn(visit(3, 60.0, 2))
    p.learn(visit(5, 60.0, 2))
    p.learn(visit(1, 60.0, 1))
    picks = [p.decide(4, 60.0) for _ in range(4000)]
    assert set(picks) == {3, 5}
    assert chi_square(np.array([picks.count(3), picks.count(5)])) < CHI2_999[1]


def test_greedy_never_stays_and_starts_uniform_over_neighbours():
    p = greedy(seed=2)
    picks = [p.decide(4, 0.0) for _ in range(8000)]
    assert 4 not in picks
    assert chi_square(np.bincount(picks, minlength=9)[[0, 1, 2, 3, 5, 6, 7, 8]]) < CHI2_999[7]
    assert set(p.decide(0, 0.0) for _ in range(200)) == {1, 3, 4}  # a corner's three neighbours


def test_random_covers_every_cell_uniformly():
    grid = Grid.square(4, 4000.0)
    p = RandomPlanner(ModelParams())
    p.reset(grid, 0, np.random.default_rng(3))
    picks = [p.decide(5, 0.0) for _ in range(16 * 500)]
    counts = np.bincount(picks, minlength=16)
    assert len(counts) == 16 and counts.min() > 0
    assert chi_square(counts) < CHI2_999[15]


def test_registry_builds_every_planner_by_name():
    for name in parse_planner_list("all"):
        planner = make_planner(name, ModelParams())
        assert planner.name == name
        planner.reset(GRID, 0, np.random.default_rng(0))
        assert 0 <= planner.decide(0, 0.0) < GRID.n_cells


def test_greedy_stay_is_the_reading_that_may_stay_and_camps_while_its_cell_pays():
    from uavmon.planners.greedy import GreedyStayPlanner

    p = make_planner("greedy-stay", ModelParams(rows=3, cols=3))
    assert isinstance(p, GreedyStayPlanner) and p.name == "greedy-stay"
    p.reset(GRID, 4, np.random.default_rng(0))
    p.learn(visit(4, 60.0, 3))  # the centre paid 30, every neighbour 0 so far
    p.learn(visit(1, 120.0, 1))
    assert p.decide(4, 120.0) == 4  # the cell itself beats the best neighbour
    p.learn(visit(4, 180.0, 0))  # the stay found nothing: the neighbour that paid 10 wins
    assert p.decide(4, 180.0) == 1
    plain = greedy()
    plain.learn(visit(4, 60.0, 3))
    assert plain.decide(4, 60.0) != 4  # the first reading never stays
