"""`uavmon-fly --vehicle fixed-wing` on the mock ArduPlane: it circles each visited cell inside
the head's range, as on ArduPlane SITL (`tests/test_sitl_plane.py`).

The mock flies a loiter as ArduPlane SITL's plane does: on a circle of WP_LOITER_RAD widened
by EAS2TAS squared (at its 1800-m field the default 60 m is a 72-m circle, outside the heads'
50 m), and settled outside even that (`sitl_mock.fixed_wing.Wing.settled_radius`). The loop
sets WP_LOITER_RAD so the promised circle is the profile's 40 m (33 m set, PARAM_VALUE
confirmed): the plane flies it 50.5 m out. Circling the start cell before the flight's epoch
the loop measures that and trims the setting until the circle is 40 m. A loop that assumed
the default radius waited for ever for the plane to hold at the start; one that did not trim
would circle outside the heads. Each leg's loiter comes after an entry on its circle's tangent.
"""

from __future__ import annotations

import json
import math
import subprocess

import pytest
from pymavlink import mavutil

from tests.processes import ENV, REPO_ROOT, python_module
from tools.plane_holds import entries_in, hold_problems, holds_in

# At 200x a stay's next loiter used to send the mock plane round a turn 114 m out (it turned
# back to an entry point it had just passed); it now flies on round the circle, as ArduPlane does.
pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]
RANGE_M = 50.0  # the heads' default range
SCENARIO = ["--area-km", "4", "--grid", "4", "--hours", "0.5", "--planner", "mdp", "--vehicle", "fixed-wing"]


def confirmed_loiter_radii(tlog) -> list[float]:
    log = mavutil.mavlink_connection(str(tlog))
    values = []
    while (msg := log.recv_match(type="PARAM_VALUE")) is not None:
        if msg.param_id == "WP_LOITER_RAD":
            values.append(msg.param_value)
    return values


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
    settings = confirmed_loiter_radii(tlog)
    assert settings[0] == 33.0  # 40 m / EAS2TAS^2 at 1900 m AMSL, whole metres down
    trials = flight["loiter_circle"][0]
    assert trials[0]["setting"] == 33.0 and trials[0]["circle_m"] > RANGE_M  # as SITL: 50.5 m
    assert trials[-1]["setting"] == settings[-1] < 33.0
    assert abs(trials[-1]["circle_m"] - 40.0) <= 2.0
    circle = trials[-1]["circle_m"]
    entries = entries_in(tlog)
    assert len(entries) >= 10
    for entry in entries:  # on the loiter's circle, passed at 1 m
        assert entry.from_centre_m == pytest.approx(circle, abs=0.5)
        assert entry.accept_m == 1.0
    holds = holds_in(tlog, RANGE_M, from_boot_ms=flight["epoch_boot_ms"][0])
    assert len(holds) >= result["visits"]["mean"] - 1  # each visit a hold (the last may be cut)
    circle_s = 2 * math.pi * 40.0 / (60 / 3.6)
    assert any(h.duration_s >= circle_s for h in holds)  # stays: long enough to go round
    assert hold_problems(holds, RANGE_M, circle_s) == []
