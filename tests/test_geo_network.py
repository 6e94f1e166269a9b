"""The grid on the globe: ENU <-> WGS84 round trips under a millimetre over a whole 100 km
network (high latitudes and the antimeridian included), cell centres that land in their own
cell after the trip through int 1e7 degrees, and exact int 1e7 encoding in every format."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmon.geo import LocalFrame, NetworkArea
from uavmon.geo.geodesic import path_length_m
from uavmon.mission.items import encode_deg
from uavmon.mission.numbers import format_deg
from uavmon.model.grid import Grid

HALF = 50_000.0  # half the paper's 100 km side
latitudes = st.floats(-85.0, 85.0)
longitudes = st.floats(-180.0, 180.0)
near_antimeridian = st.one_of(st.floats(179.0, 180.0), st.floats(-180.0, -179.0))
offsets = st.floats(-HALF, HALF)


@settings(max_examples=60, deadline=None)
@given(lat0=latitudes, lon0=st.one_of(longitudes, near_antimeridian), e=offsets, n=offsets)
def test_ground_round_trip_under_a_millimetre(lat0, lon0, e, n):
    frame = LocalFrame(lat0, lon0)
    lat, lon = frame.to_latlon(e, n)
    assert -90 <= lat <= 90 and -180 <= lon <= 180
    e2, n2 = frame.to_en(lat, lon)
    assert np.hypot(e2 - e, n2 - n) < 1e-3


@settings(max_examples=40, deadline=None)
@given(lat0=latitudes, lon0=near_antimeridian, e=offsets, n=offsets, up=st.floats(-500.0, 3000.0))
def test_3d_round_trip_under_a_millimetre(lat0, lon0, e, n, up):
    frame = LocalFrame(lat0, lon0, 1200.0)
    lat, lon, h = frame.to_wgs84(e, n, up)
    e2, n2, u2 = frame.to_enu(lat, lon, h)
    assert max(abs(e2 - e), abs(n2 - n), abs(u2 - up)) < 1e-3


def test_round_trip_is_vectorised_over_the_whole_area():
    frame = LocalFrame(0.2930, 36.8990)
    grid = np.linspace(-HALF, HALF, 101)
    e, n = (a.ravel() for a in np.meshgrid(grid, grid))
    e2, n2 = frame.to_en(*frame.to_latlon(e, n))
    assert np.max(np.hypot(e2 - e, n2 - n)) < 1e-3


@settings(max_examples=60, deadline=None)
@given(rows=st.integers(1, 20), cols=st.integers(1, 20), side_m=st.floats(500.0, 100_000.0),
       lat0=latitudes, lon0=st.one_of(longitudes, near_antimeridian))
def test_every_cell_centre_lands_in_its_own_cell(rows, cols, side_m, lat0, lon0):
    area = NetworkArea(Grid(rows, cols, side_m, side_m * 0.8), LocalFrame(lat0, lon0))
    lat, lon = area.centres_latlon.T
    # through the wire's int 1e7 degrees and back
    lat_w = np.array([encode_deg(v) / 1e7 for v in lat])
    lon_w = np.array([encode_deg(v) / 1e7 for v in lon])
    assert list(area.cells_of_latlon(lat_w, lon_w)) == list(range(rows * cols))
    assert area.contains_latlon(lat_w, lon_w).all()


@settings(max_examples=40, deadline=None)
@given(lat0=latitudes, lon0=longitudes)
def test_area_outline_is_the_grid_edge(lat0, lon0):
    area = NetworkArea(Grid.square(4, 100_000.0), LocalFrame(lat0, lon0))
    ring = np.array(area.boundary_latlon)
    e, n = area.to_en(ring[:, 0], ring[:, 1])
    on_edge = np.isclose(np.abs(e), HALF, atol=1e-3) | np.isclose(np.abs(n), HALF, atol=1e-3)
    assert on_edge.all() and len(ring) == 16
    outline = np.array(area.cell_polygon_latlon(5))
    e, n = area.to_en(outline[:, 0], outline[:, 1])
    assert set(np.round(e).astype(int)) == {-25_000, 0} and set(np.round(n).astype(int)) == {0, 25_000}


@given(value=st.integers(-1_800_000_000, 1_800_000_000))
def test_int_1e7_encoding_is_exact(value):
    assert encode_deg(value / 1e7) == value
    assert encode_deg(float(format_deg(value))) == value  # .waypoints, 8 decimals
    assert encode_deg(json.loads(json.dumps(value / 1e7))) == value  # .plan / GeoJSON
    assert encode_deg(float(repr(value / 1e7))) == value  # KML


@given(deg=st.floats(-180.0, 180.0))
def test_encoding_rounds_to_nearest(deg):
    assert abs(encode_deg(deg) - deg * 1e7) <= 0.5 + 1e-6


def test_path_length_matches_the_grid():
    area = NetworkArea(Grid.square(4, 100_000.0), LocalFrame(0.2930, 36.8990))
    lat, lon = area.centres_latlon[[0, 1, 2, 3]].T
    assert abs(path_length_m(lat, lon) - 75_000.0) < 75.0  # ground distance, ~0.1 % scale
