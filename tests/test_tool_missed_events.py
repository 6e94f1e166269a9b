"""`tools/missed_events.py` counts what the metrics count: the events left in the heads at the
end are exactly those the run did not collect, and each cell it names was left with them."""

from __future__ import annotations

import numpy as np
from sim_kit import random_walk_tracks, small_params

from tools.missed_events import missed_by_cell
from uavmon.sim.batch import run_planner
from uavmon.sim.scenario import prepare_scenario


def test_the_missed_events_are_the_ones_the_metrics_did_not_collect():
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    tracks = random_walk_tracks(np.random.default_rng(4), n_animals=5, hours=12.0, side_m=6000.0)
    sc = prepare_scenario(tracks, params, hours=12.0)
    metrics = run_planner(sc, "harvest", 1, 0)[0]
    total, missed, late, per_cell = missed_by_cell(sc, "harvest")
    assert total == metrics.events_generated
    assert missed == metrics.events_generated - metrics.events_collected > 0
    assert sum(k for k, _ in per_cell.values()) == missed and 0 <= late <= missed
    assert all(k > 0 and hours >= 0 for k, hours in per_cell.values())


def test_the_most_any_flight_collects_is_rounded_up_and_marked_below_99_percent():
    from tools.harvest_table import most_collectable

    assert most_collectable(4, 382) == "≤ 98.96 % ✗"  # 98.953 %: an upper bound rounds up
    assert most_collectable(20, 2000) == "≤ 99.00 %" and most_collectable(0, 375) == "≤ 100.00 %"
