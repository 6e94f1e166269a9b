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
import time
from pathlib import Path

import pytest

from sitl_mock.lossy_proxy import FORWARD, nth_message

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(1500)]
REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
SCENARIO = ["--area-km", "4", "--grid", "4", "--hours", "1", "--speed", "10"]


def _run(module: str, *args: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", module, *args], cwd=REPO, env=ENV, capture_output=True,
                          text=True, timeout=timeout)


# rendezvous with stay events every 20 min: in an hour of the default 60 its predictions never
# come due and it flies harvest's flight; at 20 it meets sightings (simulated: VoI 122 against
# harvest's 102), so the firmware flies its own decisions
@pytest.mark.parametrize("planner, model",
                         [("mdp", []), ("freshness", []), ("rendezvous", ["--dt-stay", "20"])])
def test_a_fresh_arducopter_flies_an_hour_as_simulated(planner, model, sitl_copter, tmp_path):
    flown, offline = tmp_path / "fly.json", tmp_path / "sim.json"
    fly = _run("uavmon.cli.fly", "--connect", sitl_copter, "--origin", "0.29,36.90", *SCENARIO, *model,
               "--planner", planner, "--json", str(flown), "--quiet", timeout=1400)
    assert fly.returncode == 0, fly.stderr[-2000:]
    sim = _run("uavmon", "simulate", *SCENARIO, *model, "--planner", planner, "--runs", "1", "--json",
               str(offline), timeout=120)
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


# ArduCopter SITL's `+` copter draws about 28 A at 12.6 V (354 W) in flight (measured in
# /work/shared/sitl/arducopter-flow.tlog); its battery monitor (BATT_MONITOR 4) counts that
# against BATT_CAPACITY, which an operator sets to the pack flown: 10 Ah, 126 Wh, a 21-minute
# pack with 25 % kept for the landing (30 % would leave 88 Wh, short of the 90 Wh that the far
# cell of a 4 km network and back takes at 10 m/s: refused before take-off), so half an hour
# needs a swap in mid-mission.
SITL_PACK_MAH = 10_000
SITL_QUAD = """
name = "sitl-quad"
cruise_speed_mps = 10.0
energy_wh = 126.0
cruise_w = 360.0
hold_w = 360.0
reserve = 0.25
turnaround_min = 1.0
"""


def _set_battery_capacity(connection: str, mah: int) -> None:
    """The operator's setup: BATT_CAPACITY to the pack's, by PARAM_SET, confirmed by PARAM_VALUE."""
    from pymavlink import mavutil

    link = mavutil.mavlink_connection(connection, source_system=250, dialect="ardupilotmega")
    try:
        assert link.wait_heartbeat(timeout=60) is not None
        for _ in range(10):
            link.mav.param_set_send(link.target_system, link.target_component, b"BATT_CAPACITY", float(mah),
                                    mavutil.mavlink.MAV_PARAM_TYPE_INT32)
            value = link.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
            if value is not None and value.param_id == "BATT_CAPACITY" and value.param_value == mah:
                return
        raise AssertionError("SITL did not take BATT_CAPACITY")
    finally:
        link.close()


def test_one_battery_swap_on_arducopter_in_mid_mission_resumes_it_and_loses_no_event(sitl_copter, tmp_path):
    _set_battery_capacity(sitl_copter, SITL_PACK_MAH)
    profile, flown = tmp_path / "sitl-quad.toml", tmp_path / "fly.json"
    profile.write_text(SITL_QUAD)
    scenario = ["--area-km", "4", "--grid", "4", "--hours", "0.5"]
    fly = _run("uavmon.cli.fly", "--connect", sitl_copter, "--origin", "0.29,36.90", *scenario,
               "--vehicle", str(profile), "--planner", "tsp", "--json", str(flown), "--quiet", timeout=1400)
    assert fly.returncode == 0, fly.stderr[-2000:]
    (got,) = json.loads(flown.read_text())
    flight = got["flight"]
    assert flight["runs_completed"] == 1 and flight["ended_by"] == ""
    [swaps] = flight["swaps"]
    swapped = [s for s in swaps if "airborne_s" in s]
    assert swapped, swaps  # landed, disarmed, battery reset, re-armed, took off again
    assert all(s["touchdown_s"] < s["airborne_s"] for s in swapped), swaps
    assert got["flights"]["mean"] >= 2
    # the mission resumed where the battery stopped it: the leg it had to leave, then more visits
    first = swapped[0]
    assert first["takeoff_s"] < 1800 and 0 <= first["resumes_to"] < 16
    assert got["visits"]["mean"] > first["visits_before"] + 1
    events = flight["events"][0]
    assert events["counted_twice"] == events["lost"] == 0
    assert events["counted"] == got["events_collected"]["mean"]
    assert all(r["identical"] for r in flight["readback"]), flight["readback"]


def test_a_write_whose_ack_the_radio_lost_is_found_on_board_arducopter_and_not_written_again(
        sitl_copter_over_radio, tmp_path):
    # ArduPilot stores each item as it comes and acknowledges the write after: a radio that
    # dies just then loses only the ACK (MissionItemProtocol::transfer_is_complete)
    radio, gcs_port = sitl_copter_over_radio
    radio.cut_at(FORWARD, nth_message("MISSION_ACK", 8))  # a write of the rolling mission, in flight
    flown = tmp_path / "fly.json"
    args = ["--connect", f"udpin:127.0.0.1:{gcs_port}", "--origin", "0.29,36.90", "--area-km", "4",
            "--grid", "4", "--hours", "0.5", "--speed", "10", "--planner", "mdp", "--json", str(flown),
            "--quiet"]
    fly = subprocess.Popen([sys.executable, "-m", "uavmon.cli.fly", *args], cwd=REPO, env=ENV,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 600
        while not radio.is_cut and fly.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert radio.is_cut, "no 8th MISSION_ACK"
        time.sleep(5.0)  # past the heartbeat timeout (ArduCopter's GCS failsafe is off by default)
        radio.mend()
        _, stderr = fly.communicate(timeout=1400)
    finally:
        fly.kill()
    assert fly.returncode == 0, stderr[-2000:]
    (got,) = json.loads(flown.read_text())
    flight = got["flight"]
    [recovery] = flight["recoveries"]
    assert not recovery["rebooted"] and recovery["mission_on_board"] and recovery["resumed_in_place"]
    # found by the recovery (measured: true), or settled before it by reading the item back
    assert recovery["last_write_landed"] in (True, None)
    assert flight["reseats"] == 0
    # [takeoff, speed, start] and one waypoint per decision: none was appended twice
    assert flight["readback"] == [{"items": 3 + flight["decisions"]["mean"], "identical": True}]
    events = flight["events"][0]
    assert events["counted_twice"] == events["lost"] == 0
