"""`uavmon mission upload/download` as a user runs them (subprocesses), against MAVSDK's
MissionRawServer as the vehicle, plus the errors a user meets before and without a vehicle."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from mavsdk.plugins.mission_raw_server import MissionRawServerResult

from sitl_mock import MockVehicle, free_udp_port
from sitl_mock.mavsdk_autopilot import MavsdkAutopilot, as_tuple
from uavmon.mavlink.flavour import flavour_for
from uavmon.mavlink.mission_transfers import list_difference
from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.files import read_mission

pytestmark = pytest.mark.timeout(60)
REPO_ROOT = Path(__file__).resolve().parents[1]
TSP_WAYPOINTS = REPO_ROOT / "missions" / "tsp_4x4_nanyuki.waypoints"


def uavmon(*args: str, timeout: float = 30) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=REPO_ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def autopilot():
    port = free_udp_port()
    server = MavsdkAutopilot(port)
    yield server
    server.close()


@pytest.mark.slow
def test_upload_a_waypoints_file_to_mavsdk_and_record_a_tlog(autopilot, tmp_path):
    autopilot.reset()
    tlog = tmp_path / "upload.tlog"
    run = uavmon("mission", "upload", str(TSP_WAYPOINTS), "--connect",
                 f"udpin:127.0.0.1:{autopilot.gcs_port}", "--tlog", str(tlog))
    assert run.returncode == 0, run.stderr
    assert "uploaded 20 mission items" in run.stdout and "verified by read-back" in run.stdout
    assert "connected to generic (system 1, component 1)" in run.stderr
    [(result, received)] = autopilot.incoming(1)
    assert result == MissionRawServerResult.SUCCESS
    expected = read_mission(TSP_WAYPOINTS).items
    assert [as_tuple(i) for i in received] == [as_tuple(i) for i in expected]
    dump = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types",
                           "MISSION_COUNT,MISSION_ITEM_INT,MISSION_ACK,HEARTBEAT", str(tlog)],
                          capture_output=True, text=True, timeout=30)
    assert dump.returncode == 0, dump.stderr
    assert "MISSION_COUNT" in dump.stdout and "count : 20" in dump.stdout  # sent by us
    assert dump.stdout.count("MISSION_ITEM_INT") >= 40  # ours out, the read-back in
    assert "MISSION_ACK" in dump.stdout and "autopilot : 0" in dump.stdout  # the vehicle's


@pytest.mark.slow
def test_download_to_a_plan_file_round_trips(autopilot, tmp_path):
    autopilot.reset()
    connect = f"udpin:127.0.0.1:{autopilot.gcs_port}"
    assert uavmon("mission", "upload", str(TSP_WAYPOINTS), "--connect", connect).returncode == 0
    out = tmp_path / "back.plan"
    run = uavmon("mission", "download", "--connect", connect, "-o", str(out), "--home",
                 "0.6321352,36.5621095")
    assert run.returncode == 0, run.stderr
    assert f"wrote {out} (plan): 20 mission items" in run.stdout
    assert read_mission(out).items == read_mission(TSP_WAYPOINTS).items


def test_malformed_connection_string_is_one_line_and_exit_2():
    run = uavmon("mission", "upload", str(TSP_WAYPOINTS), "--connect", "udpin:14550")
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0 and "Traceback" not in run.stderr
    assert "bad connection string 'udpin:14550'" in run.stderr


@pytest.mark.slow
def test_unreachable_vehicle_is_exit_1_with_a_timeout_message(tmp_path):
    port = free_udp_port()
    out = tmp_path / "never.waypoints"
    run = uavmon("mission", "download", "--connect", f"udpin:127.0.0.1:{port}", "--timeout",
                 "0.5", "-o", str(out))
    assert run.returncode == 1
    last = run.stderr.strip().splitlines()[-1]
    assert last == f"uavmon: error: no heartbeat from a vehicle on udpin:127.0.0.1:{port} within 0.5 s"
    assert "Traceback" not in run.stderr and not out.exists()


@pytest.mark.slow
def test_bad_inputs_are_refused_before_any_connection(tmp_path):
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t95.0\t36.5\t0\t1\n")
    checks = [
        (("mission", "upload", str(bad), "--connect", "udpin:127.0.0.1:9"), "bad.waypoints:2"),
        (("mission", "download", "--connect", "udpin:127.0.0.1:9", "-o", str(tmp_path / "x.txt")),
         "unknown mission file extension '.txt'"),
        (("mission", "upload", str(TSP_WAYPOINTS), "--connect", "udpin:127.0.0.1:9", "--type",
          "geofence"), "--type: expected one of mission, fence, rally"),
        (("mission", "upload", str(TSP_WAYPOINTS), "--connect", "udpin:127.0.0.1:9", "--type",
          "rally"), "--type rally needs rally points"),
        (("mission", "upload", str(TSP_WAYPOINTS), "--connect", "udpin:127.0.0.1:9",
          "--signing-key", "abc"), "--signing-key: expected 64 hex digits"),
        (("mission", "upload", str(TSP_WAYPOINTS), "--connect", "udpin:127.0.0.1:9", "--sysid",
          "300"), "--sysid: '300' is out of range 1..255"),
    ]
    for args, expected in checks:
        run = uavmon(*args)
        assert run.returncode == 2, (args, run.stderr)
        assert expected in run.stderr and run.stderr.strip().count("\n") == 0, run.stderr


@pytest.mark.parametrize("flavour, name", [("ardupilot", "tsp_4x4_nanyuki.waypoints"),
                                           ("px4", "tsp_4x4_nanyuki.plan")])
@pytest.mark.slow
def test_round_trip_with_the_mock(flavour, name, tmp_path):
    source = REPO_ROOT / "missions" / name
    out = tmp_path / f"back{source.suffix}"
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=flavour, speedup=20) as mock:
        connect = f"udpout:127.0.0.1:{mock.port()}"
        up = uavmon("mission", "upload", str(source), "--connect", connect)
        assert up.returncode == 0, up.stderr
        assert "verified by read-back" in up.stdout
        down = uavmon("mission", "download", "--connect", connect, "-o", str(out))
        assert down.returncode == 0, down.stderr
    sent, got = read_mission(source), read_mission(out)
    if flavour == "ardupilot":  # it keeps only what a copter uses; home comes from the vehicle
        ardupilot = flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
        assert list_difference(sent.items, got.items, ardupilot) is None
        assert (round(got.home.lat_deg, 6), round(got.home.lon_deg, 6)) == \
            (round(mock.home[0], 6), round(mock.home[1], 6))
    else:
        assert got.items == sent.items and got.firmware == "px4"


def heartbeat_sources(tlog: Path) -> set[int]:
    if not tlog.exists():
        return set()
    log = mavutil.mavlink_connection(str(tlog))
    return {msg.get_srcSystem() for msg in iter(lambda: log.recv_match(type="HEARTBEAT"), None)}


def test_a_killed_session_still_leaves_a_valid_tlog(tmp_path):
    import signal
    import time

    tlog = tmp_path / "killed.tlog"
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=5) as mock:
        env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
        # Waits for a system 7 that never comes, recording both directions meanwhile.
        proc = subprocess.Popen([sys.executable, "-m", "uavmon", "mission", "download", "--connect",
                                 f"udpout:127.0.0.1:{mock.port()}", "--target-system", "7",
                                 "--timeout", "30", "-o", str(tmp_path / "x.plan"), "--tlog", str(tlog)],
                                cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            end = time.monotonic() + 20
            while time.monotonic() < end and heartbeat_sources(tlog) != {1, 255}:
                time.sleep(0.1)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
    assert heartbeat_sources(tlog) == {1, 255}  # the vehicle's and ours, recorded before the kill
    dump = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", str(tlog)],
                          capture_output=True, text=True, timeout=30)
    assert dump.returncode == 0 and "BAD_DATA" not in dump.stdout
    assert not (tmp_path / "x.plan").exists()


@pytest.mark.slow
def test_ctrl_c_during_an_ardupilot_upload_puts_the_previous_mission_back(tmp_path):
    import signal
    import time

    from scripted_vehicle import ScriptedVehicle

    from uavmon.mission.items import CMD_NAV_WAYPOINT, FRAME_GLOBAL, MissionItem, encode_deg

    home = MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=encode_deg(0.63), y=encode_deg(36.56), z=1800.0)
    previous = [MissionItem(i + 1, 6, CMD_NAV_WAYPOINT, x=encode_deg(0.63 + 0.001 * i),
                            y=encode_deg(36.56), z=50.0) for i in range(3)]
    port = free_udp_port()
    # Item 5 never gets through while the new mission goes up, so the upload stalls there.
    peer = ScriptedVehicle(port, mission=[home, *previous],
                           faults=lambda event, seq: "drop" if (event, seq) == ("item", 5) else None)
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    try:
        proc = subprocess.Popen([sys.executable, "-m", "uavmon", "mission", "upload", str(TSP_WAYPOINTS),
                                 "--connect", f"udpin:127.0.0.1:{port}", "--item-timeout", "1"],
                                cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        end = time.monotonic() + 20
        while time.monotonic() < end and (5, "MISSION_ITEM_INT") not in peer.received_items:
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=20)
    finally:
        peer.close()
    assert proc.returncode == 1
    assert stderr.strip().splitlines()[-1] == (
        "uavmon: error: upload of 20 mission items failed: interrupted; "
        "the previous mission (3 items) was restored on the vehicle and read back")
    assert [(i.x, i.y, i.z) for i in peer.mission[1:]] == [(i.x, i.y, i.z) for i in previous]
