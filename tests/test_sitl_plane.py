"""`uavmon-fly --vehicle fixed-wing` flies an hour on a freshly booted ArduPlane SITL (skipped
without ARDUPLANE_SITL), circling each visited cell inside the heads' range (from the tlog).

What the flight needs from ArduPlane, and gets: WP_LOITER_RAD set for the profile's 40-m circle
(33 m at 1900 m AMSL, confirmed by PARAM_VALUE), then, circling the start cell before the
flight's epoch, trimmed until the circle flown is 40 m or tightens no more (SITL's L1 loiter
settles outside the circle it is given: 33 m set flies 50.5 m out at 16.7 m/s); each leg's
loiter entered from its circle's tangent (straight at the centre, the capture swings out to
55-70 m); a cruise airspeed; holds that do not run out before the next loiter is on board (a
finished mission is an RTL), each ended at its beat by MAV_CMD_DO_SET_MISSION_CURRENT. The
pack is set to the profile's (BATT_CAPACITY, as the copter's swap test does): SITL's plane
draws ~11 A at 12.3 V (~140 W, the profile's 150), so 24.5 Ah is its 300 Wh, two hours; the
hour needs no landing.

The heads have their default 50-m range. The network is 3.2 km across (800-m cells), so the
loop flies the profile's 60 km/h: on a 4-km network at 10x it must fly 1-km legs in a round
less two margins, 69 km/h, and at that speed SITL's plane circles no tighter than 42.8 m and
swings out to 55 m entering each circle, tangent or not (the loop warns when the circle it
measures is outside the range). Measured figures: docs/fixed_wing.md.

Run alone, under the SITL lock: `flock /work/sitl.lock pytest -n 0 tests/test_sitl_plane.py`.
"""

from __future__ import annotations

import json
import math

import pytest

from tests.test_sitl_fly import _run, _set_battery_capacity
from tools.plane_holds import hold_problems, holds_in

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(1500)]
PACK_MAH = 24_500  # the fixed-wing profile's 300 Wh at SITL's 12.3 V
RANGE_M = 50.0
SCENARIO = ["--area-km", "3.2", "--grid", "4", "--hours", "1", "--vehicle", "fixed-wing"]
PLANNER = "mdp"  # it stays over a cell for whole rounds: holds long enough to go round


def test_arduplane_flies_an_hour_circling_each_visited_cell_inside_the_heads_range(sitl_plane, tmp_path):
    _set_battery_capacity(sitl_plane, PACK_MAH)
    flown, offline, tlog = tmp_path / "fly.json", tmp_path / "sim.json", tmp_path / "fly.tlog"
    fly = _run("uavmon.cli.fly", "--connect", sitl_plane, "--origin", "0.29,36.90", *SCENARIO, "--planner",
               PLANNER, "--range", str(RANGE_M), "--tlog", str(tlog), "--json", str(flown), "--quiet",
               timeout=1400)
    assert fly.returncode == 0, fly.stderr[-2000:]
    (got,) = json.loads(flown.read_text())
    flight = got["flight"]
    assert flight["runs_completed"] == 1 and flight["ended_by"] == "" and not got["partial"]
    assert all(r["identical"] for r in flight["readback"]), flight["readback"]
    events = flight["events"][0]
    assert events["counted_twice"] == events["lost"] == 0
    assert events["counted"] == got["events_collected"]["mean"]
    trials = flight["loiter_circle"][0]
    assert trials[0]["setting"] == 33.0 and trials[-1]["setting"] < 33.0, trials
    assert trials[-1]["circle_m"] <= 45.0, trials  # trimmed: inside the heads' range with room
    holds = holds_in(tlog, RANGE_M, from_boot_ms=flight["epoch_boot_ms"][0])
    assert len(holds) >= got["visits"]["mean"] - 1, len(holds)
    circle_s = 2 * math.pi * 55.0 / 17.0  # the circle as flown, at the slowest it flies
    assert sum(h.duration_s >= circle_s for h in holds) >= 3  # the stays, long enough to go round
    assert hold_problems(holds, RANGE_M, circle_s) == []
    sim = _run("uavmon", "simulate", *SCENARIO, "--planner", PLANNER, "--runs", "1", "--json", str(offline),
               timeout=120)
    assert sim.returncode == 0, sim.stderr
    (want,) = json.loads(offline.read_text())
    # as the copter's hour (tests/test_sitl_fly.py): within 10 % of the events, 15 % of the VoI
    assert abs(got["events_collected"]["mean"] - want["events_collected"]["mean"]) <= \
        0.1 * want["events_collected"]["mean"]
    assert abs(got["voi_total"]["mean"] - want["voi_total"]["mean"]) <= 0.15 * want["voi_total"]["mean"]
