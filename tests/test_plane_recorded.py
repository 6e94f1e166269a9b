"""The hour `tests/test_sitl_plane.py` flew on ArduPlane SITL with the heads' default 50-m range,
read again from its recording (tests/fixtures/sitl/flights/, the tlog cut down by
`tools/trim_tlog.py`): what CI, which has no SITL, checks of the real firmware's circles.

Recorded on 4.7.0-dev at 10x: 33 m set flew 50.4 m out, the loop trimmed it to 24 m (41.7 m)
before the epoch; then 53 holds, none outside 50 m (47.4 m the farthest), each leg's loiter
flown into from a waypoint on its circle's tangent.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import pytest
from pymavlink import mavutil

from tools.plane_holds import entries_in, hold_problems, holds_in

FLIGHTS = Path(__file__).parent / "fixtures" / "sitl" / "flights"
RANGE_M = 50.0


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> tuple[Path, dict, dict]:
    tlog = tmp_path_factory.mktemp("plane") / "plane-hour-50m.tlog"
    tlog.write_bytes(gzip.decompress((FLIGHTS / "plane-hour-50m.tlog.gz").read_bytes()))
    (flown,) = json.loads((FLIGHTS / "plane-hour-50m.json").read_text())
    (simulated,) = json.loads((FLIGHTS / "plane-hour-50m-simulate.json").read_text())
    return tlog, flown, simulated


def test_every_hold_of_the_sitl_hour_is_inside_the_heads_range(recorded) -> None:
    tlog, flown, _ = recorded
    holds = holds_in(tlog, RANGE_M, from_boot_ms=flown["flight"]["epoch_boot_ms"][0])
    assert len(holds) >= flown["visits"]["mean"] - 1
    circle_s = 2 * math.pi * 45.0 / (60 / 3.6)
    assert sum(h.duration_s >= circle_s for h in holds) >= 3
    assert hold_problems(holds, RANGE_M, circle_s) == []
    # Before the epoch the start cell's circle was measured at the first setting, outside 50 m:
    # read from boot, that hold is the one the trim was for.
    before = holds_in(tlog, RANGE_M)
    assert max(h.max_m for h in before) > RANGE_M


def test_the_loiter_radius_was_trimmed_until_the_circle_was_the_profiles(recorded) -> None:
    tlog, flown, _ = recorded
    log = mavutil.mavlink_connection(str(tlog))
    settings = []
    while (msg := log.recv_match(type="PARAM_VALUE")) is not None:
        settings.append(msg.param_value)
    trials = flown["flight"]["loiter_circle"][0]
    assert settings[0] == trials[0]["setting"] == 33.0 and trials[0]["circle_m"] > RANGE_M
    assert settings[-1] == trials[-1]["setting"] < 33.0 and abs(trials[-1]["circle_m"] - 40.0) <= 2.0


def test_each_legs_loiter_was_entered_from_its_circles_tangent(recorded) -> None:
    tlog, flown, _ = recorded
    circle = flown["flight"]["loiter_circle"][0][-1]["circle_m"]
    entries = entries_in(tlog)
    assert len(entries) >= 20
    for entry in entries:
        assert entry.from_centre_m == pytest.approx(circle, abs=0.5)


def test_the_sitl_hour_collected_what_the_simulator_does(recorded) -> None:
    _, flown, simulated = recorded
    events = flown["flight"]["events"][0]
    assert events["lost"] == events["counted_twice"] == 0 and flown["flight"]["short_visits"] == 0
    assert flown["events_collected"]["mean"] == simulated["events_collected"]["mean"]
    assert flown["voi_total"]["mean"] == pytest.approx(simulated["voi_total"]["mean"], rel=0.02)
