"""`uavmon-fly --vehicle fixed-wing` on the mock ArduPlane: it circles each visited cell inside
the head's range, as on ArduPlane SITL (`tests/test_sitl_plane.py`).

The mock flies a loiter as ArduPlane does, on a circle of WP_LOITER_RAD widened by EAS2TAS
squared: at its 1800-m field the default 60 m is a 72-m circle, outside the heads' 50 m. The
loop sets WP_LOITER_RAD so the circle is the profile's 40 m (33 m set, PARAM_VALUE confirmed);
a loop that assumed the default radius waited for ever for the plane to hold at the start.
"""

from __future__ import annotations

import json
import math
import subprocess

import pytest
from pymavlink import mavutil

from tests.processes import ENV, REPO_ROOT, python_module
from tools.plane_holds import hold_problems, holds_in

# At 200x a stay's next loiter used to send the mock plane round a turn 114 m out (it turned
# back to an entry point it had just passed); it now flies on round the circle, as ArduPlane does.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]
RANGE_M = 50.0  # the heads' default range
SCENARIO = ["--area-km", "4", "--grid", "4", "--hours", "0.5", "--planner", "mdp", "--vehicle", "fixed-wing"]


def confirmed_loiter_radius(tlog) -> float | None:
    log = mavutil.mavlink_connection(str(tlog))
    value = None
    while (msg := log.recv_match(type="PARAM_VALUE")) is not None:
        if msg.param_id == "WP_LOITER_RAD":
            value = msg.param_value
    return value


def test_the_mock_plane_circles_each_visited_cell_inside_the_heads_range(tmp_path):
    out, tlog = tmp_path / "fly.json", tmp_path / "fly.tlog"
    command = python_module("uavmon.cli.fly", "--mock", "--autopilot", "arduplane", *SCENARIO,
                            "--speedup", "200", "--quiet", "--tlog", str(tlog), "--json", str(out))
    done = subprocess.run(command, cwd=REPO_ROOT, env=ENV, capture_output=True, text=True, timeout=100)
    assert done.returncode == 0, done.stderr[-2000:]
    (result,) = json.loads(out.read_text())
    flight = result["flight"]
    assert flight["runs_completed"] == 1 and not result["partial"]
    events = flight["events"][0]
    assert events["counted_twice"] == events["lost"] == 0
    assert confirmed_loiter_radius(tlog) == 33.0  # 40 m / EAS2TAS^2 at 1900 m AMSL, whole metres down
    holds = holds_in(tlog, RANGE_M)
    assert len(holds) >= result["visits"]["mean"] - 1  # each visit a hold (the last may be cut)
    circle_s = 2 * math.pi * 40.0 / (60 / 3.6)
    assert any(h.duration_s >= circle_s for h in holds)  # stays: long enough to go round
    assert hold_problems(holds, RANGE_M, circle_s) == []
