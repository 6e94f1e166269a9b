"""The fixed wing's way into its circle and the trim of its loiter radius, on hand-made numbers
(the flights that use them: tests/test_fly_plane.py on the mock, tests/test_sitl_plane.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavmon.fly.hold_circle import MAX_CHANGES, CircleTrial, measured_circle, next_setting, settled
from uavmon.fly.loiter_entry import tangent_entry


def flown_for(setting: float) -> float:
    return 1.2 * setting  # EAS2TAS² at ~1900 m, about


def setting_for(circle_m: float) -> float:
    return float(max(1, math.floor(circle_m / 1.2)))


@pytest.mark.parametrize("clockwise", [True, False])
def test_the_entry_is_where_the_track_touches_the_circle_going_its_way_round(clockwise: bool) -> None:
    start, centre, radius = (100.0, -200.0), (700.0, 600.0), 40.0
    point = tangent_entry(start, centre, radius, clockwise)
    assert point is not None
    track = np.subtract(point, start)
    to_centre = np.subtract(centre, point)
    assert math.hypot(*to_centre) == pytest.approx(radius)
    assert float(np.dot(track, to_centre)) == pytest.approx(0.0, abs=1e-6)  # a tangent
    # the centre on the right of the track (east of north) for a clockwise circle
    cross = track[0] * to_centre[1] - track[1] * to_centre[0]
    assert (cross < 0) == clockwise


def test_due_north_into_a_clockwise_circle_the_entry_lies_west_of_the_line() -> None:
    point = tangent_entry((0.0, 0.0), (0.0, 1000.0), 40.0, True)
    assert point is not None
    along = math.sqrt(1000.0**2 - 40.0**2)
    assert point[0] == pytest.approx(-along * 40.0 / 1000.0)
    assert point[1] == pytest.approx(along * math.sqrt(1 - 0.04**2))


def test_no_entry_from_next_to_the_circle() -> None:
    assert tangent_entry((0.0, 0.0), (0.0, 59.0), 40.0, True) is None  # within 1.5 radii
    assert tangent_entry((0.0, 0.0), (0.0, 100.0), 0.0, True) is None  # a hovering vehicle's


def test_the_trim_takes_the_excess_off_the_setting_at_the_firmwares_scale() -> None:
    # As ArduPlane SITL at 16.7 m/s: 33 m set (40 promised) flies 50.5 m out
    first = [CircleTrial(33.0, 50.5, 0.1)]
    assert next_setting(first, 40.0, flown_for, setting_for) == 24.0  # 39.6 - 10.5 = 29.1 m promised
    assert next_setting([*first, CircleTrial(24.0, 41.5, 0.1)], 40.0, flown_for, setting_for) is None


def test_the_trim_stops_when_a_lower_setting_no_longer_tightens_the_circle() -> None:
    # As ArduPlane SITL at 19.2 m/s: no circle tighter than ~42.8 m, whatever the setting
    trials = [CircleTrial(33.0, 53.3, 0.1), CircleTrial(22.0, 43.1, 0.1), CircleTrial(19.0, 42.9, 0.5)]
    assert next_setting(trials[:2], 40.0, flown_for, setting_for) == 19.0
    assert next_setting(trials, 40.0, flown_for, setting_for) is None


def test_the_trim_leaves_a_circle_that_is_tight_enough_and_gives_up_after_its_changes() -> None:
    assert next_setting([CircleTrial(33.0, 38.0, 0.1)], 40.0, flown_for, setting_for) is None
    assert next_setting([CircleTrial(33.0, 41.9, 0.1)], 40.0, flown_for, setting_for) is None  # within 2 m
    assert next_setting([CircleTrial(33.0, math.nan, math.inf)], 40.0, flown_for, setting_for) is None
    many = [CircleTrial(40.0 - 5 * k, 60.0 - 5 * k, 0.1) for k in range(MAX_CHANGES + 1)]
    assert next_setting(many, 30.0, flown_for, setting_for) is None


def test_a_turn_is_measured_by_its_median_distance_and_settled_by_its_spread() -> None:
    angles = np.linspace(0.0, 2 * math.pi, 40, endpoint=False)
    east, north = 500.0 + 42.0 * np.sin(angles), 300.0 + 42.0 * np.cos(angles)
    circle, spread = measured_circle(east, north, (500.0, 300.0))
    assert circle == pytest.approx(42.0) and spread == pytest.approx(0.0, abs=1e-9)
    assert settled(circle, spread)
    swing = 42.0 + 15.0 * np.sin(angles)  # a capture still swinging out and in
    east, north = 500.0 + swing * np.sin(angles), 300.0 + swing * np.cos(angles)
    circle, spread = measured_circle(east, north, (500.0, 300.0))
    assert not settled(circle, spread)
    assert measured_circle(np.zeros(0), np.zeros(0), (0.0, 0.0))[1] == math.inf
