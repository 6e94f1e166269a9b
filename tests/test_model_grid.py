"""The grid: indices, centres, the nine actions with fewer at edges and corners."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmon.errors import BadInput
from uavmon.model.grid import ACTION_NAMES, STAY, Grid, parse_grid


def test_corner_edge_inner_action_counts():
    grid = Grid.square(4, 100_000)
    assert len(grid.actions(0)) == 4  # top-left corner: E, S, SE, stay
    assert [ACTION_NAMES[a] for a in grid.actions(0)] == ["E", "S", "SE", "stay"]
    assert len(grid.actions(1)) == 6  # northern edge
    assert len(grid.actions(5)) == 9  # inner cell
    assert len(grid.actions(15)) == 4  # bottom-right corner
    assert grid.target(5, 0) == 1 and grid.target(5, STAY) == 5
    with pytest.raises(ValueError):
        grid.target(0, 0)  # north from the top row


def test_one_by_one_grid_only_stays():
    grid = Grid.square(1, 1000)
    assert grid.actions(0) == [STAY]
    assert grid.neighbours(0) == []


def test_top_left_is_north_west():
    grid = Grid.square(4, 100_000)
    x, y = grid.centre(0)
    assert (x, y) == (-37_500.0, 37_500.0)
    assert grid.centre(15) == (37_500.0, -37_500.0)


@given(st.integers(1, 12), st.integers(1, 12), st.floats(10.0, 2e5), st.floats(10.0, 2e5))
def test_every_centre_lies_in_its_own_cell(rows, cols, w, h):
    grid = Grid(rows, cols, w, h)
    c = grid.centres
    assert np.array_equal(grid.cells_of(c[:, 0], c[:, 1]), np.arange(grid.n_cells))
    for cell in range(grid.n_cells):
        assert grid.cell(*grid.row_col(cell)) == cell


def test_boundaries_and_outside_points():
    grid = Grid.square(2, 10.0)
    cells = grid.cells_of([5.0, -5.0, 0.0, 5.01, np.nan], [-5.0, 5.0, 0.0, 0.0, 0.0])
    assert cells.tolist() == [3, 0, 3, -1, -1]


def test_parse_grid():
    assert parse_grid("4") == (4, 4)
    assert parse_grid("3x5") == (3, 5)
    for bad in ("0", "x", "four", "2x0"):
        with pytest.raises(BadInput):
            parse_grid(bad)
