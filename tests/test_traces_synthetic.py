"""Synthetic zebras and tortoises: seeded, species-like, and exportable as Movebank CSV."""

from datetime import datetime, timezone

import numpy as np
import pytest

from uavmon.traces import load_raw, read_movebank, write_movebank
from uavmon.traces.projection import local_metres
from uavmon.traces.stats import animal_summaries, step_stats
from uavmon.traces.synthetic import tortoise, zebra


@pytest.fixture(scope="module")
def zebras():
    return zebra()


@pytest.fixture(scope="module")
def tortoises():
    return tortoise()


def arrays(raw):
    return raw.animal, raw.time_s, raw.lat_deg, raw.lon_deg


@pytest.mark.parametrize("make", [zebra, tortoise])
def test_same_seed_same_tracks_other_seed_other_tracks(make):
    small = {"n_animals": 3, "days": 2.0}
    a, b, c = make(seed=7, **small), make(seed=7, **small), make(seed=8, **small)
    assert all(np.array_equal(x, y) for x, y in zip(arrays(a), arrays(b), strict=True))
    assert not np.array_equal(a.lat_deg, c.lat_deg)
    assert np.array_equal(a.time_s, c.time_s)


def test_the_papers_shapes(zebras, tortoises):
    assert zebras.n_animals == 5 and zebras.n_fixes == 5 * 14 * 144
    assert tortoises.n_animals == 10 and tortoises.n_fixes == 10 * 90 * 24
    first = datetime.fromtimestamp(zebras.time_s[0], tz=timezone.utc)
    assert (first.year, first.month) == (2005, 6)
    last = datetime.fromtimestamp(tortoises.time_s[-1], tz=timezone.utc)
    assert (last.year, last.month, last.day) == (2013, 3, 31)
    assert set(np.diff(zebras.time_s[:2016])) == {600.0}
    assert set(np.diff(tortoises.time_s[:2160])) == {3600.0}
    lat0, lon0 = 0.2930, 36.8990  # around the default origin
    assert abs(np.median(zebras.lat_deg) - lat0) < 0.2 and abs(np.median(zebras.lon_deg) - lon0) < 0.2


def test_zebra_movement_is_zebra_like(zebras):
    s = step_stats(zebras)
    assert 15.0 < s.step_median_m < 120.0  # grazing and resting most of the time
    assert 200.0 < s.step_p90_m < 900.0  # directed treks of several hundred metres per 10 min
    assert 0.6 < s.within_1km_1h_share < 0.95  # roams more than buffalo (95 %)
    for a in animal_summaries(zebras):
        assert 3.0 < max(a.bbox_ew_km, a.bbox_ns_km) < 40.0


def test_zebras_return_to_favoured_places(zebras):
    """Each zebra comes back to some 1 km square on at least 5 different days out of 14."""
    e, n = local_metres(zebras)
    day = ((zebras.time_s - zebras.time_s[0]) // 86400).astype(int)
    square = (np.floor(e / 1000).astype(int) * 100_003 + np.floor(n / 1000).astype(int))
    for a in range(zebras.n_animals):
        mine = zebras.animal == a
        pairs = np.unique(np.stack((square[mine], day[mine])), axis=1)
        _, days_per_square = np.unique(pairs[0], return_counts=True)
        assert days_per_square.max() >= 5


def test_tortoise_home_ranges_are_small_and_stable(tortoises):
    s = step_stats(tortoises)
    assert s.step_median_m < 25.0 and 20.0 < s.step_p90_m < 200.0
    assert s.within_1km_1h_share == 1.0
    e, n = local_metres(tortoises)
    for a, summary in enumerate(animal_summaries(tortoises)):
        extent_m = 1000 * max(summary.bbox_ew_km, summary.bbox_ns_km)
        assert 200.0 < extent_m < 1500.0
        months = np.array_split(np.flatnonzero(tortoises.animal == a), 3)  # Jan, Feb, Mar
        centres = [(e[m].mean(), n[m].mean()) for m in months]
        drift = max(np.hypot(x - centres[0][0], y - centres[0][1]) for x, y in centres)
        assert drift < 0.5 * extent_m  # the same home range all season


def test_options_scale_the_run():
    raw = load_raw("tortoise:animals=40,days=3,interval=30")
    assert raw.n_animals == 40 and raw.n_fixes == 40 * 3 * 48
    assert raw.names[0] == "tortoise-01" and raw.names[-1] == "tortoise-40"


@pytest.mark.parametrize("name", ["z.csv", "z.csv.gz"])
def test_export_and_read_back_identically(tmp_path, name):
    raw = zebra(n_animals=2, days=1.0, seed=3)
    path = tmp_path / name
    write_movebank(raw, path)
    back = read_movebank(path)
    assert back.names == raw.names and back.skipped == {}
    assert all(np.array_equal(x, y) for x, y in zip(arrays(raw), arrays(back), strict=True))
    if name.endswith(".csv"):
        assert path.read_text().splitlines()[1].startswith("2005-06-01 00:00:00.000,36.")
