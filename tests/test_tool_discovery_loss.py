"""`tools/discovery_loss.py`: each sighting classed by what the flight knew when it happened,
and the VoI it sums is the flights' own."""

from __future__ import annotations

import numpy as np
import pytest
from sim_kit import wandering_world

from tools.discovery_loss import CLASSES, losses, sighting_classes
from uavmon.model.events import EventTable
from uavmon.sim.batch import run_planner
from uavmon.sim.references import clairvoyant_once

HOUR = 3600.0


def test_a_stay_is_first_then_unfound_until_a_visit_hands_one_over_then_known():
    # animal 0: cell 1 at 0, 1, 2 h, then cell 2 at 3 h, back in cell 1 at 4 h; animal 1: cell 1 at 0.5 h
    t = np.array([0.0, HOUR, 2 * HOUR, 3 * HOUR, 4 * HOUR, 0.5 * HOUR])
    events = EventTable(t_s=t, cell=np.array([1, 1, 1, 2, 1, 1], dtype=np.int32),
                        animal=np.array([0, 0, 0, 0, 0, 1], dtype=np.int32), ir=np.full(6, 10.0), n_cells=3)
    collected = {(1, HOUR): HOUR + 100.0, (1, 0.0): HOUR + 100.0, (1, 0.5 * HOUR): HOUR + 100.0}
    kinds = dict(sighting_classes(events, 10 * HOUR, collected))
    assert kinds == {0: "first", 1: "unfound", 2: "known", 3: "first", 4: "first", 5: "first"}
    assert set(kinds.values()) <= set(CLASSES)
    assert dict(sighting_classes(events, 1.5 * HOUR, collected)) == {0: "first", 1: "unfound", 5: "first"}


@pytest.fixture(scope="module")
def small_world():
    return wandering_world(3, n_animals=6)


def test_the_classes_add_up_to_each_flights_voi_and_events(small_world):
    found = losses(small_world, "harvest")
    planner = run_planner(small_world, "harvest", 1, 0)[0]
    best = clairvoyant_once(small_world, 0, 0)
    assert sum(n for n, _, _ in found.values()) == int(np.count_nonzero(small_world.events.t_s
                                                                        <= small_world.horizon_s))
    assert sum(v for _, v, _ in found.values()) == pytest.approx(planner.voi_total, rel=1e-9)
    assert sum(c for _, _, c in found.values()) == pytest.approx(best.voi_total, rel=1e-9)
    assert found["known"][0] > 0 and found["first"][0] > 0


@pytest.mark.parametrize("args", [["--planner", "nope"], ["--grids", "4,x"]])
def test_a_bad_planner_or_grid_is_refused_with_status_2(args, capsys):
    from tools.discovery_loss import main

    with pytest.raises(SystemExit) as stop:
        main(args)
    assert stop.value.code == 2
    assert "Traceback" not in capsys.readouterr().err
