"""The traces API other parts call: load_raw / load_tracks / default_hours on every source."""

import numpy as np
import pytest

from tools.shared_data import DATASETS
from uavmon.errors import BadInput
from uavmon.model import Tracks
from uavmon.traces import DEFAULT_HOURS, default_hours, load_raw, load_tracks

AREA = 100_000.0


@pytest.mark.parametrize("dataset", ["zebra", "tortoise", str(DATASETS / "buffalo.csv"),
                                     str(DATASETS / "coati.csv")])
def test_load_tracks_fills_the_network(dataset):
    tracks = load_tracks(dataset, area_w_m=AREA, area_h_m=AREA)
    assert isinstance(tracks, Tracks) and tracks.n_fixes > 1000
    assert tracks.t_s.min() == 0.0
    edges = pytest.approx([-AREA / 2, AREA / 2], abs=1e-6)
    assert [tracks.x_m.min(), tracks.x_m.max()] == edges
    assert [tracks.y_m.min(), tracks.y_m.max()] == edges


def test_default_hours():
    assert DEFAULT_HOURS == {"zebra": 70.0, "tortoise": 200.0}
    assert default_hours("zebra") == 70.0 and default_hours("tortoise") == 200.0
    assert default_hours(str(DATASETS / "buffalo.csv")) is None


def test_generator_options_in_the_name():
    raw = load_raw("zebra:animals=3,days=2,interval=30")
    assert raw.n_animals == 3 and raw.n_fixes == 3 * 2 * 48
    assert np.all(np.diff(raw.time_s[:48]) == 1800.0)


@pytest.mark.parametrize("dataset, message", [
    ("zebr", "unknown dataset 'zebr'"),
    ("zebra:legs=4", "unknown option 'legs=4'"),
    ("zebra:days=x", "days must be a float"),
    ("zebra:animals=0", "animals must be positive"),
    ("nowhere.csv", "nowhere.csv: no such file"),
])
def test_bad_dataset_names(dataset, message):
    with pytest.raises(BadInput, match=message):
        load_raw(dataset)
