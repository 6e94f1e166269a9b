"""Events from hand-made traces: moves, stays every Δt, fixes outside the area."""

import numpy as np

from uavmon.model.events import events_from_tracks
from uavmon.model.grid import Grid
from uavmon.model.tracks import Tracks

GRID = Grid.square(2, 1000.0)  # cells: 0 NW, 1 NE, 2 SW, 3 SE
NW, NE = (-250.0, 250.0), (250.0, 250.0)


def make(fixes):
    """fixes: list of (animal, t_min, (x, y))."""
    a, t, xy = zip(*fixes, strict=True)
    xy = np.array(xy)
    return Tracks(np.array(a), np.array(t) * 60.0, xy[:, 0], xy[:, 1], names=["a", "b"])


def test_move_makes_event_and_first_fix_too():
    tracks = make([(0, 0, NW), (0, 10, NW), (0, 20, NE), (0, 30, NW)])
    ev = events_from_tracks(tracks, GRID, dt_stay_s=3600, ir=10)
    assert (ev.t_s / 60).tolist() == [0, 20, 30]
    assert ev.cell.tolist() == [0, 1, 0]
    assert ev.ir.tolist() == [10, 10, 10]


def test_stay_makes_one_event_per_window():
    fixes = [(0, m, NW) for m in range(0, 190, 10)]  # 3 h in one cell, 10-min fixes
    ev = events_from_tracks(make(fixes), GRID, dt_stay_s=3600, ir=10)
    assert (ev.t_s / 60).tolist() == [0, 60, 120, 180]


def test_stay_window_with_irregular_fixes():
    fixes = [(0, 0, NW), (0, 70, NW), (0, 125, NW), (0, 400, NW)]
    ev = events_from_tracks(make(fixes), GRID, dt_stay_s=3600, ir=1)
    assert (ev.t_s / 60).tolist() == [0, 70, 125, 400]
    ev = events_from_tracks(make(fixes), GRID, dt_stay_s=3 * 3600, ir=1)
    assert (ev.t_s / 60).tolist() == [0, 400]


def test_outside_fixes_make_no_event_and_reentry_is_a_move():
    out = (5000.0, 0.0)
    fixes = [(0, 0, NW), (0, 10, out), (0, 20, NW)]
    ev = events_from_tracks(make(fixes), GRID, dt_stay_s=3600, ir=1)
    assert (ev.t_s / 60).tolist() == [0, 20]


def test_animals_are_independent_and_sorted_by_time():
    fixes = [(1, 5, NE), (0, 0, NW), (0, 10, NE), (1, 15, NW)]
    ev = events_from_tracks(make(fixes), GRID, dt_stay_s=3600, ir=1)
    assert (ev.t_s / 60).tolist() == [0, 5, 10, 15]
    assert ev.animal.tolist() == [0, 1, 0, 1]
    per_cell = ev.per_cell()
    assert (per_cell[1][0] / 60).tolist() == [5, 10]
    assert ev.counts_per_cell().tolist() == [2, 2, 0, 0]
