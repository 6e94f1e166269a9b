"""`uavmon-fly` as a user runs it (subprocesses): it agrees with `uavmon simulate`, flies an
external mock over `--connect`, records a tlog that pymavlink's mavlogdump reads, leaves a
valid partial JSON on Ctrl-C or a lost vehicle, and refuses bad options in one line."""

from __future__ import annotations

import contextlib
import json
import signal
import subprocess
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.processes import ENV, REPO_ROOT, Process, python_module

pytestmark = pytest.mark.timeout(120)
# A shortened scenario: one simulated hour over a 10 km network (2.5 km cells, legs of 3-4
# rounds), a denser synthetic herd so there is something to collect.
SCENARIO = ["--dataset", "zebra:animals=100", "--hours", "1", "--area-km", "10"]
FAST = ["--speedup", "1000", "--margin", "60"]  # 60 vehicle seconds = 60 ms of wall time per decision
# The agreement flights get 120 ms of wall time per decision: at 60 ms, a busy 2-core machine made
# one visit in ten late now and then, and a late visit sends the MDP on another flight.
AGREE = ["--speedup", "500", "--margin", "60"]
SEEDS = 3


def run(module: str, *args: str, timeout: float = 200) -> subprocess.CompletedProcess:
    return subprocess.run(python_module(module, *args), cwd=REPO_ROOT, env=ENV, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def offline(tmp_path_factory) -> dict[str, dict]:
    out = tmp_path_factory.mktemp("offline") / "simulate.json"
    done = run("uavmon", "simulate", *SCENARIO, "--planner", "mdp,tsp", "--runs", str(SEEDS),
               "--json", str(out))
    assert done.returncode == 0, done.stderr
    return {r["planner"]: r for r in json.loads(out.read_text())}


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
@pytest.mark.slow
@pytest.mark.timeout(240)
def test_the_closed_loop_agrees_with_the_offline_simulator(autopilot, offline, tmp_path):
    out = tmp_path / "fly.json"
    done = run("uavmon.cli.fly", "--mock", "--autopilot", autopilot, *SCENARIO, *AGREE,
               "--planner", "mdp,tsp", "--runs", str(SEEDS), "--quiet", "--json", str(out))
    assert done.returncode == 0, done.stderr
    assert "VoI" in done.stdout and "idle s" in done.stdout  # simulate's table, then the flight's
    results = {r["planner"]: r for r in json.loads(out.read_text())}
    for planner in ("mdp", "tsp"):
        online, reference = results[planner], offline[planner]
        flight = online["flight"]
        detail = (f"{planner}: online {online['voi_total']} {online['events_collected']}, offline "
                  f"{reference['voi_total']} {reference['events_collected']}; idle {flight['idle_s']}, "
                  f"short {flight['short_visits']}, late {flight['late_arrivals']}")
        assert online["runs"] == SEEDS and not online["partial"], detail
        voi, voi_ref = online["voi_total"]["mean"], reference["voi_total"]["mean"]
        events, events_ref = online["events_collected"]["mean"], reference["events_collected"]["mean"]
        assert abs(voi - voi_ref) <= 0.05 * voi_ref, detail
        assert abs(events - events_ref) <= 0.02 * events_ref, detail
        assert online["events_generated"] == reference["events_generated"]
        assert set(online) >= set(reference) - {"parameters"}  # the same object, and more
        assert flight["autopilot"] == {"ardupilot": "ArduPilot", "px4": "PX4"}[autopilot]
        assert flight["mock"] and flight["speedup"] == 500.0 and flight["runs_completed"] == SEEDS
        assert flight["decisions"]["mean"] >= online["visits"]["mean"]
        assert flight["uploads"] >= flight["decisions"]["mean"] * SEEDS and flight["retries"] >= 0
        assert flight["idle_s"]["total"] >= 0 and len(flight["idle_s"]["per_run"]) == SEEDS
        assert len(flight["wall_s"]["per_run"]) == SEEDS and flight["margin_s"] == 60.0
        assert [r["identical"] for r in flight["readback"]] == [True] * SEEDS, flight["readback"]


def test_the_mock_arduplane_flies_its_visits_as_loiters_and_ends_circling_home(tmp_path):
    """A fixed wing cannot hold over a cell: each visit is a NAV_LOITER_TIME round the centre
    (tests/test_mock_plane.py), the read-back matches what was written, and the flight ends
    with the plane circling over home (a return that waited for it to disarm would time out)."""
    out = tmp_path / "fly.json"
    done = run("uavmon.cli.fly", "--mock", "--autopilot", "arduplane", *SCENARIO, *FAST, "--planner", "tsp",
               "--runs", "1", "--quiet", "--json", str(out))
    assert done.returncode == 0, done.stderr
    (result,) = json.loads(out.read_text())
    flight = result["flight"]
    assert flight["runs_completed"] == 1 and not result["partial"] and flight["decisions"]["mean"] > 5
    assert flight["readback"][0]["identical"]
    # What it collects is not asserted: the plan's legs assume the scenario's cruise speed, which
    # the plane's AIRSPEED_MAX may not reach until vehicle profiles tell the planner its speeds.


@pytest.mark.slow
def test_fly_an_external_mock_over_connect_with_a_tlog_mavlogdump_reads(tmp_path, mock_process):
    # 1000x: the 40 s margin is 40 ms of wall time, room for a loaded machine's hiccups.
    mock = mock_process("--autopilot", "px4", "--speedup", "1000", "--link", "udpin:127.0.0.1:0",
                        "--companion-link", "udpin:127.0.0.1:0")
    gcs, heads = mock.connect_strings()
    out, tlog = tmp_path / "fly.json", tmp_path / "flight.tlog"
    home = ["--origin", "0.2930,36.8990"]  # the mock's default home is the network centre
    done = run("uavmon.cli.fly", "--connect", gcs, "--heads-connect", heads, *home, "--dataset",
               "zebra:animals=100", "--hours", "0.5", "--area-km", "10", "--grid", "3", "--margin", "40",
               "--planner", "greedy", "--tlog", str(tlog), "--json", str(out))
    assert done.returncode == 0, done.stderr
    assert "connected to PX4 (system 1, component 1)" in done.stderr
    [result] = json.loads(out.read_text())
    flight = result["flight"]
    assert not flight["mock"] and flight["autopilot"] == "PX4" and flight["connection"] == gcs
    assert 400 < flight["speedup"] < 2500  # measured from the vehicle's clock
    # It flew (a machine loaded past its cores makes some arrivals late: fewer visits).
    assert result["visits"]["mean"] >= 3 and flight["offers"] > 0
    assert flight["readback"] == [{"items": 3, "identical": True}]
    assert result["runs"] == 1 and not result["partial"]
    dump = run("pymavlink.tools.mavlogdump", "--types", "MISSION_COUNT,MISSION_ITEM_INT,GLOBAL_POSITION_INT",
               str(tlog), timeout=60)
    assert dump.returncode == 0, dump.stderr
    assert dump.stdout.count("MISSION_COUNT") >= flight["uploads"]  # ours
    assert "GLOBAL_POSITION_INT" in dump.stdout  # the vehicle's
    assert "command : 16" in dump.stdout  # NAV_WAYPOINT items we sent


def flight_in_background(tmp_path: Path, *args: str) -> tuple[Process, Path]:
    out = tmp_path / "partial.json"
    return Process("uavmon.cli.fly", *args, "--json", str(out)), out


def reached_in_tlog(tlog: Path, at_least_seq: int) -> bool:
    """Whether the vehicle reported reaching an item numbered `at_least_seq` or more, as the
    flight's tlog has recorded it so far (the link flushes it every 0.1 s)."""
    if not tlog.exists():
        return False
    log = mavutil.mavlink_connection(str(tlog))
    try:
        while (msg := log.recv_match(type="MISSION_ITEM_REACHED")) is not None:
            if msg.get_srcSystem() == 1 and msg.seq >= at_least_seq:
                return True
        return False
    finally:
        log.close()


def test_ctrl_c_writes_a_valid_partial_json_stops_the_mock_and_exits_130(tmp_path):
    tlog = tmp_path / "flight.tlog"
    process, out = flight_in_background(tmp_path, "--mock", *SCENARIO[:2], "--area-km", "10", "--hours", "50",
                                        "--speedup", "500", "--tlog", str(tlog))
    _, started = process.wait_match(r"started the mock .*\(pid (\d+)\)")
    mock_pid = int(started.group(1))
    process.wait_line(r"connected to ArduPilot")
    # Interrupted once the vehicle has flown past the start cell (home, takeoff, speed, start
    # cell, then the first waypoint a decision wrote: seq 4), so some visits were made.
    deadline = time.monotonic() + 60
    while not reached_in_tlog(tlog, 4):
        assert process.popen.poll() is None and time.monotonic() < deadline, process.stderr()
        with contextlib.suppress(subprocess.TimeoutExpired):
            process.popen.wait(0.1)  # a wait on the flight, which ends it early if it exits
    process.popen.send_signal(signal.SIGINT)
    code, _stdout, stderr = process.finish(30)
    assert code == 130, stderr
    assert "interrupted; results so far written to" in stderr and "Traceback" not in stderr
    [result] = json.loads(out.read_text())
    assert result["partial"] and result["flight"]["ended_by"] == "interrupted"
    assert result["flight"]["runs_completed"] == 0 and result["runs"] == 1
    assert 0 < result["flight"]["partial_run"]["flight_hours"] < 50
    assert result["visits"]["mean"] == result["flight"]["partial_run"]["visits"] > 0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".partial.json")]  # no temp left
    stat = Path(f"/proc/{mock_pid}/stat")
    assert not stat.exists() or stat.read_text().split()[2] == "Z"  # the mock is gone


@pytest.mark.slow
def test_a_lost_vehicle_ends_the_flight_with_partial_results_and_exit_1(tmp_path, mock_process):
    mock = mock_process("--autopilot", "ardupilot", "--speedup", "500", "--link", "udpin:127.0.0.1:0",
                        "--companion-link", "udpin:127.0.0.1:0")
    gcs, heads = mock.connect_strings()
    process, out = flight_in_background(tmp_path, "--connect", gcs, "--heads-connect", heads,
                                        *SCENARIO[:2], "--area-km", "10", "--hours", "50",
                                        "--reconnect-timeout", "3")
    process.wait_line(r"connected to ArduPilot")
    time.sleep(2.0)  # mid-flight (a flight reports no visits on a pipe)
    mock.kill()  # the vehicle vanishes mid-flight
    code, _stdout, stderr = process.finish(60)
    assert code == 1, stderr
    assert "heartbeat was lost" in stderr and "Traceback" not in stderr
    assert "did not come back within 3 s" in stderr
    [result] = json.loads(out.read_text())
    assert result["partial"] and result["flight"]["ended_by"] == "vehicle lost"


@pytest.mark.parametrize(("args", "message"), [
    (["--hours", "2"], "give either --mock"),
    (["--mock", "--connect", "udpin:0.0.0.0:14550"], "give either --mock"),
    (["--mock", "--speedup", "fast"], "--speedup: expected a number, got 'fast'"),
    (["--mock", "--autopilot", "inav"], "--autopilot: expected ardupilot, px4 or arduplane, got 'inav'"),
    (["--mock", "--alt", "150"], "--alt: 150 m is above the altitude limit of 120 m"),
    (["--mock", "--origin", "95,10"], "--origin: latitude 95 is outside [-90, 90]"),
    (["--connect", "udpin:0.0.0.0:14550", "--speedup", "10"], "--speedup is for --mock"),
    (["--mock", "--range", "2000", "--area-km", "10"], "--range: 2000 m reaches past half a cell"),
    (["--mock", "--bogus"], "unrecognized arguments: --bogus"),
    (["--connect", "nonsense://x"], "connection"),
])
@pytest.mark.slow
def test_bad_options_are_one_line_and_exit_2(args, message):
    done = run("uavmon.cli.fly", *args, timeout=30)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uavmon-fly: error: ") and message in lines[0], lines
