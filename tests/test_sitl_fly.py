"""`uavmon-fly --connect` flies a freshly booted ArduCopter SITL end to end (skipped without it).

The flight waits for what the firmware needs (position, mission storage, pre-arm), takes
off in GUIDED, flies the rolling mission in AUTO with the heads' handovers, and ends with
RTL, touchdown and disarm. What it collects must agree with `uavmon simulate` of the same
scenario: within 10 % of the events and 15 % of the VoI (the issue's bound; measured, the
MDP flight equals the offline run). The copter is planned at 10 m/s (`--speed`): ArduCopter
SITL's `+` frame tops out near 11 m/s, below the paper's 16.7.

Run alone (a starved SITL latches flow_of_ctrl): `flock /work/sitl.lock pytest -n 0 tests/test_sitl_fly.py`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(1500)]
REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
SCENARIO = ["--area-km", "4", "--grid", "4", "--hours", "1", "--speed", "10"]


def _run(module: str, *args: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=REPO, env=ENV, capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("planner", ["mdp", "freshness"])
def test_a_fresh_arducopter_flies_an_hour_as_simulated(planner, sitl_copter, tmp_path):
    flown, offline = tmp_path / "fly.json", tmp_path / "sim.json"
    fly = _run("uavmon.cli.fly", "--connect", sitl_copter, "--origin", "0.29,36.90", *SCENARIO,
               "--planner", planner, "--json", str(flown), "--quiet", timeout=1400)
    assert fly.returncode == 0, fly.stderr[-2000:]
    sim = _run("uavmon", "simulate", *SCENARIO, "--planner", planner, "--runs", "1", "--json", str(offline),
               timeout=120)
    assert sim.returncode == 0, sim.stderr
    (got,), (want,) = json.loads(flown.read_text()), json.loads(offline.read_text())
    flight = got["flight"]
    assert flight["runs_completed"] == 1 and flight["ended_by"] == ""
    assert all(r["identical"] for r in flight["readback"]), flight["readback"]  # what it wrote is on board
    events = flight["events"][0]
    assert events["counted_twice"] == events["lost"] == 0
    assert abs(got["events_collected"]["mean"] - want["events_collected"]["mean"]) <= \
        0.1 * want["events_collected"]["mean"]
    assert abs(got["voi_total"]["mean"] - want["voi_total"]["mean"]) <= 0.15 * want["voi_total"]["mean"]
