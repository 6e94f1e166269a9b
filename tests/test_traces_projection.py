"""Projection into the network: the fitted box, keep_aspect, true scale, the two clocks."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

from uavmon.errors import BadInput
from uavmon.traces import RawTracks, project
from uavmon.traces.projection import bbox_centre, local_metres

W, H = 100_000.0, 60_000.0
TOL = 1e-6  # metres


def raw_of(lat, lon, animal=None, t=None):
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    animal = np.zeros(len(lat), int) if animal is None else np.asarray(animal)
    t = np.arange(len(lat)) * 600.0 + 1e9 if t is None else np.asarray(t, float)
    return RawTracks(animal, t, lat, lon, [f"a{i}" for i in range(int(animal.max()) + 1)])


def test_default_fit_fills_the_area_on_each_axis():
    raw = raw_of([-24.9, -24.5, -24.7, -24.95], [31.8, 31.85, 32.0, 31.9])
    tr = project(raw, W, H)
    assert tr.x_m.min() == pytest.approx(-W / 2, abs=TOL) and tr.x_m.max() == pytest.approx(W / 2, abs=TOL)
    assert tr.y_m.min() == pytest.approx(-H / 2, abs=TOL) and tr.y_m.max() == pytest.approx(H / 2, abs=TOL)
    # order along each axis is kept: the northernmost fix is on the north edge
    assert tr.y_m[np.argmax(raw.lat_deg)] == pytest.approx(H / 2, abs=TOL)


def test_keep_aspect_fits_the_larger_side_and_centres_the_other():
    raw = raw_of([0.0, 0.1], [36.0, 36.5])  # ~55 km E-W, ~11 km N-S
    e, n = local_metres(raw)
    tr = project(raw, W, W, keep_aspect=True)
    assert [tr.x_m.min(), tr.x_m.max()] == pytest.approx([-W / 2, W / 2], abs=TOL)
    assert tr.y_m.min() == pytest.approx(-tr.y_m.max(), abs=TOL)
    ratio = (tr.y_m.max() - tr.y_m.min()) / (tr.x_m.max() - tr.x_m.min())
    assert ratio == pytest.approx(np.ptp(n) / np.ptp(e), rel=1e-12)


def test_true_scale_keeps_geodesic_distances_and_centres_the_box():
    rng = np.random.default_rng(1)
    lat = -24.7 + rng.uniform(-0.1, 0.1, 50)
    lon = 31.9 + rng.uniform(-0.1, 0.1, 50)
    tr = project(raw_of(lat, lon), W, H, true_scale=True)
    _, _, geodesic = Geod(ellps="WGS84").inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    planar = np.hypot(np.diff(tr.x_m), np.diff(tr.y_m))
    assert planar == pytest.approx(geodesic, rel=2e-5)  # topocentric plane, within ~15 km
    assert tr.x_m.min() == pytest.approx(-tr.x_m.max(), abs=TOL)
    assert tr.y_m.min() == pytest.approx(-tr.y_m.max(), abs=TOL)


def test_true_scale_leaves_fixes_outside_a_small_area():
    tr = project(raw_of([0.0, 0.5], [36.0, 36.0]), 10_000.0, 10_000.0, true_scale=True)
    assert np.abs(tr.y_m).max() == pytest.approx(27_640, rel=1e-3)  # half of 0.5 deg of latitude


def test_clock_starts_at_the_earliest_fix_or_at_each_animals_first():
    t = np.array([5000.0, 5600.0, 2000.0, 2600.0, 3200.0]) + 1.2e9
    raw = raw_of([0, 0.01, 0.02, 0.03, 0.04], [36, 36.01, 36.02, 36.03, 36.04], [0, 0, 1, 1, 1], t)
    shared = project(raw, W, H)
    assert shared.t_s.tolist() == [3000.0, 3600.0, 0.0, 600.0, 1200.0]
    aligned = project(raw, W, H, align_starts=True)
    assert aligned.t_s.tolist() == [0.0, 600.0, 0.0, 600.0, 1200.0]


@pytest.mark.parametrize("lat, lon", [
    ([0.29], [36.9]),  # one fix
    ([0.29] * 4, [36.9] * 4),  # all fixes identical
])
def test_degenerate_boxes_sit_on_the_centre(lat, lon):
    for keep_aspect in (False, True):
        tr = project(raw_of(lat, lon), W, H, keep_aspect=keep_aspect)
        assert np.all(tr.x_m == 0.0) and np.all(tr.y_m == 0.0)


def test_zero_width_axis_sits_on_the_centre_line():
    raw = raw_of([0.0, 0.1, 0.2], [36.9, 36.9, 36.9])  # one meridian
    for keep_aspect in (False, True):
        tr = project(raw, W, H, keep_aspect=keep_aspect)
        assert np.all(np.abs(tr.x_m) < 1e-3)
        assert [tr.y_m.min(), tr.y_m.max()] == pytest.approx([-H / 2, H / 2], abs=TOL)


def test_tracks_across_the_antimeridian():
    lat, lon = np.array([-17.0, -17.01, -16.99]), np.array([179.995, -179.995, 179.99])
    assert bbox_centre(lat, lon)[1] == pytest.approx(179.9975)
    tr = project(raw_of(lat, lon), W, H, true_scale=True)
    assert np.ptp(tr.x_m) < 2_000.0  # ~1.6 km wide, not the whole globe


boxes = st.tuples(st.floats(-70, 70), st.floats(-179, 179), st.floats(1e-4, 0.5), st.floats(1e-4, 0.5))


@settings(max_examples=60, deadline=None)
@given(boxes, st.integers(2, 40), st.integers(0, 2**32 - 1), st.booleans())
def test_every_fix_lands_inside_the_area(box, count, seed, keep_aspect):
    lat0, lon0, dlat, dlon = box
    rng = np.random.default_rng(seed)
    raw = raw_of(lat0 + rng.uniform(0, dlat, count), lon0 + rng.uniform(0, dlon, count))
    tr = project(raw, W, H, keep_aspect=keep_aspect)
    assert np.all(np.abs(tr.x_m) <= W / 2) and np.all(np.abs(tr.y_m) <= H / 2)
    hits_w = np.isclose([tr.x_m.min(), tr.x_m.max()], [-W / 2, W / 2], atol=1e-6).all()
    hits_h = np.isclose([tr.y_m.min(), tr.y_m.max()], [-H / 2, H / 2], atol=1e-6).all()
    assert (hits_w or hits_h) if keep_aspect else (hits_w and hits_h)


@pytest.mark.parametrize("w, h", [(0.0, H), (W, -1.0), (float("nan"), H)])
def test_area_must_be_positive(w, h):
    with pytest.raises(BadInput, match="network area must be positive"):
        project(raw_of([0.0, 0.1], [36.0, 36.1]), w, h)
