"""The TSP tour: closed, every cell once per cycle, optimal lengths on full grids."""

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.tour import closed_tour, tour_length
from uavmon.planners.tsp import TspPlanner

SIDE = 25_000.0


def square_cells(rows: int, cols: int) -> Grid:
    return Grid(rows, cols, cols * SIDE, rows * SIDE)


@settings(max_examples=60, deadline=None)
@given(rows=st.integers(2, 9), cols=st.integers(2, 9))
def test_full_grid_tour_is_a_closed_king_move_cycle_of_optimal_length(rows, cols):
    grid = square_cells(rows, cols)
    tour = closed_tour(grid)
    n = rows * cols
    assert tour[0] == 0
    assert sorted(tour) == list(range(n))  # every cell exactly once per cycle
    steps = [grid.distances[a, b] for a, b in zip(tour, tour[1:] + tour[:1], strict=True)]
    assert max(steps) <= SIDE * math.sqrt(2) * (1 + 1e-12)  # closed: the last cell is next to 0
    expected = n * SIDE if n % 2 == 0 else (n - 1 + math.sqrt(2)) * SIDE
    assert math.isclose(tour_length(grid, tour), expected, rel_tol=1e-12)


def test_even_square_grids_have_length_n_squared_side():
    for n in (2, 4, 6, 8):
        grid = square_cells(n, n)
        assert math.isclose(tour_length(grid, closed_tour(grid)), n * n * SIDE, rel_tol=1e-12)


def test_single_row_or_column_goes_out_and_back():
    for rows, cols in ((1, 5), (4, 1), (1, 2)):
        grid = square_cells(rows, cols)
        tour = closed_tour(grid)
        assert set(tour) == set(range(grid.n_cells)) and tour[0] == 0
        assert math.isclose(tour_length(grid, tour), 2 * (grid.n_cells - 1) * SIDE)
    assert closed_tour(square_cells(1, 1)) == [0]


def brute_force_length(grid: Grid) -> float:
    d = grid.distances
    best = math.inf
    for perm in itertools.permutations(range(1, grid.n_cells)):
        tour = (0, *perm)
        best = min(best, sum(d[a, b] for a, b in zip(tour, tour[1:] + tour[:1], strict=True)))
    return best


def test_non_square_cells_heuristic_is_optimal_on_small_grids():
    cases = ((2, 3, 30_000.0, 100_000.0), (3, 2, 100_000.0, 40_000.0), (3, 3, 90_000.0, 30_000.0))
    for rows, cols, w, h in cases:
        grid = Grid(rows, cols, w, h)
        tour = closed_tour(grid)
        assert sorted(tour) == list(range(grid.n_cells)) and tour[0] == 0
        assert math.isclose(tour_length(grid, tour), brute_force_length(grid), rel_tol=1e-9)


def test_non_square_cells_large_grid_tour_is_sound():
    grid = Grid(4, 6, 100_000.0, 100_000.0)  # 16.7 km x 25 km cells
    tour = closed_tour(grid)
    assert sorted(tour) == list(range(24))
    # Never worse than the serpentine of unit steps, and each of the 24 legs is at least a cell width.
    assert tour_length(grid, tour) <= 450_000.0 + 1e-6
    assert tour_length(grid, tour) >= 24 * grid.cell_w


def test_planner_repeats_the_tour():
    grid = square_cells(4, 4)
    planner = TspPlanner(ModelParams())
    planner.reset(grid, 0, np.random.default_rng(0))
    cell, seen = 0, []
    for _ in range(3 * 16):
        cell = planner.decide(cell, 0.0)
        seen.append(cell)
    tour = closed_tour(grid)
    assert seen == (tour[1:] + tour[:1]) * 3
