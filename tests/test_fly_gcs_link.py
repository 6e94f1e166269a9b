"""`uavmon-fly --mock --gcs CONN`: a second ground station watches, and commands, the flight uavmon
drives. The second ground station is pymavlink calling itself system 255, component 190, as
QGroundControl does and as uavmon does: only the link tells the two apart, so the vehicle must
answer each on its own link. Real mock process, real UDP/TCP on 127.0.0.1."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

from sitl_mock import free_udp_port
from sitl_mock.watching_gcs import ARDUCOPTER_AUTO, ARMED, SAFETY_S, Watcher
from tests.processes import ENV, REPO_ROOT, MockProcess, Process
from uavmon.mavlink.wire import mavlink

pytestmark = pytest.mark.timeout(240)
# Four simulated hours at 500x: about half a minute of wall time, long enough to watch.
FLIGHT = ["--dataset", "zebra:animals=100", "--hours", "4", "--area-km", "10", "--speedup", "500"]
CMD_GET_HOME_POSITION = 410  # a command uavmon never sends: its ACK belongs to the watcher alone


def fly(tmp_path: Path, *args: str) -> tuple[Process, Path]:
    """uavmon-fly in the background, its stderr lines collected as they come."""
    out = tmp_path / "fly.json"
    return Process("uavmon.cli.fly", *args, "--json", str(out), stdout=subprocess.DEVNULL), out


def finish(process: Process, out: Path) -> dict:
    code, _, stderr = process.finish(SAFETY_S * 3)
    assert code == 0, stderr[-1000:]
    assert "Traceback" not in stderr
    [result] = json.loads(out.read_text())
    assert result["runs"] == 1 and not result["partial"], result["flight"]
    assert result["flight"]["readback"][0]["identical"], result["flight"]["readback"]
    return result


def stop(process: subprocess.Popen) -> None:
    """After a failure: do not leave the flight (and its mock) running."""
    if process.poll() is None:
        process.terminate()
        process.wait(SAFETY_S)


def tlog_messages(path: Path) -> list:
    log = mavutil.mavlink_connection(str(path))
    found = []
    while (msg := log.recv_match()) is not None:
        if msg.get_type() != "BAD_DATA":
            found.append(msg)
    return found


@pytest.mark.slow
def test_a_second_gcs_with_uavmons_own_identity_watches_downloads_and_commands_mid_flight(tmp_path):
    watcher = Watcher("udpin:127.0.0.1:0")  # QGroundControl's side: it listens, the vehicle sends
    tlog = tmp_path / "uavmon.tlog"
    process, out = fly(tmp_path, "--mock", "--autopilot", "ardupilot", *FLIGHT, "--tlog", str(tlog),
                            "--gcs", f"udpout:127.0.0.1:{watcher.port}")
    try:
        _, started = process.wait_match(r"started the mock.*watching ground stations' link\(s\) (\S+)",
                                        SAFETY_S)
        assert started.group(1) == f"udpout:127.0.0.1:{watcher.port}"
        beat = watcher.expect("the vehicle's heartbeat", lambda m: m.get_type() == "HEARTBEAT")
        assert (beat.get_srcComponent(), beat.type) == (1, mavlink.MAV_TYPE_QUADROTOR)
        watcher.request_streams()
        flying = watcher.expect("a heartbeat armed in AUTO", lambda m: m.get_type() == "HEARTBEAT"
                                and m.custom_mode == ARDUCOPTER_AUTO and m.base_mode & ARMED)

        first = watcher.download_mission()
        home = watcher.command(CMD_GET_HOME_POSITION)
        assert home.result == mavlink.MAV_RESULT_ACCEPTED
        assert (home.target_system, home.target_component) == (255, 190)
        watcher.expect("HOME_POSITION", lambda m: m.get_type() == "HOME_POSITION")
        mode = watcher.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                               ARDUCOPTER_AUTO)  # the operator confirms AUTO: answered, flight goes on
        assert mode.result == mavlink.MAV_RESULT_ACCEPTED

        reached = len(watcher.of_type("MISSION_ITEM_REACHED"))
        watcher.expect("two more waypoints reached", lambda m: len(watcher.of_type("MISSION_ITEM_REACHED"))
                       >= reached + 2, since=watcher.mark())
        second = watcher.download_mission()
        assert process.popen.poll() is None, "the flight ended before the watcher had seen it change"
        result = finish(process, out)
    finally:
        process.kill()
        watcher.close()

    # What the watcher saw: the vehicle, its telemetry, its STATUSTEXT, its mission changing.
    assert flying.get_srcSystem() == 1
    positions = {(m.lat, m.lon) for m in watcher.of_type("GLOBAL_POSITION_INT")}
    assert len(positions) > 10  # the vehicle moves
    assert watcher.of_type("STATUSTEXT") and watcher.of_type("MISSION_CURRENT")
    for mission in (first, second):
        assert [item.seq for item in mission] == list(range(len(mission))) and len(mission) >= 2
        assert all((item.target_system, item.target_component) == (255, 190) for item in mission)
    assert [(i.x, i.y) for i in first[1:]] != [(i.x, i.y) for i in second[1:]]  # the rolling mission

    # What uavmon saw: only its own answers, though the watcher had its system and component.
    sent_by_us = [m for m in tlog_messages(tlog) if m.get_srcSystem() == 255]
    from_vehicle = [m for m in tlog_messages(tlog) if m.get_srcSystem() == 1]
    assert not [m for m in from_vehicle
                if m.get_type() == "COMMAND_ACK" and m.command == CMD_GET_HOME_POSITION]

    def count(messages, *names):
        return sum(1 for m in messages if m.get_type() in names)

    assert count(from_vehicle, "MISSION_COUNT") <= count(sent_by_us, "MISSION_REQUEST_LIST")
    assert count(from_vehicle, "MISSION_ITEM_INT", "MISSION_ITEM") <= count(
        sent_by_us, "MISSION_REQUEST_INT", "MISSION_REQUEST")
    mode_acks = [m for m in from_vehicle if m.get_type() == "COMMAND_ACK" and m.command == 176]
    assert len(mode_acks) <= count([m for m in sent_by_us if getattr(m, "command", None) == 176],
                                   "COMMAND_LONG", "COMMAND_INT")
    # Every waypoint the watcher read is one uavmon wrote (seq 0 is the vehicle's home).
    written = {(m.seq, m.command, m.x, m.y) for m in sent_by_us if m.get_type() == "MISSION_ITEM_INT"}
    for item in first[1:] + second[1:]:
        assert (item.seq, item.command, item.x, item.y) in written
    assert result["visits"]["mean"] >= 10


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
@pytest.mark.slow
def test_ground_stations_that_connect_to_the_vehicle_over_udp_and_tcp(autopilot, tmp_path):
    listening = Watcher("tcpin:127.0.0.1:0")  # the vehicle connects to it (`--gcs tcp:`)
    watchers = [listening]
    links = ["udpin:127.0.0.1:0", "tcpin:127.0.0.1:0", f"tcp:127.0.0.1:{listening.port}"]
    process, out = fly(tmp_path, "--mock", "--autopilot", autopilot, *FLIGHT,
                            *[arg for link in links for arg in ("--gcs", link)])
    try:
        _, found = process.wait_match(r"ground stations' link\(s\) (udpin:\S+), (tcpin:\S+), tcp:", SAFETY_S)
        _, host, port = found.group(1).split(":")
        watchers.append(Watcher(f"udpout:{host}:{port}"))  # the vehicle learns it from its heartbeats
        _, host, port = found.group(2).split(":")
        watchers.append(Watcher(f"tcp:{host}:{port}"))
        for watcher in watchers:
            watcher.expect("the vehicle's heartbeat", lambda m: m.get_type() == "HEARTBEAT")
            watcher.request_streams()
            ack = watcher.command(CMD_GET_HOME_POSITION)
            assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        for watcher in watchers:  # once the UAV is up at the flight's altitude, each reads the mission
            watcher.expect("a position 50 m up", lambda m: m.get_type() == "GLOBAL_POSITION_INT"
                           and m.relative_alt > 50_000)
            mission = watcher.download_mission()
            assert mavlink.MAV_CMD_NAV_WAYPOINT in [item.command for item in mission], mission
        assert process.popen.poll() is None
        finish(process, out)
    finally:
        process.kill()
        for watcher in watchers:
            watcher.close()


def run_fly(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uavmon.cli.fly", *args], cwd=REPO_ROOT, env=ENV,
                          capture_output=True, text=True, timeout=SAFETY_S)


def one_line_exit_2(done: subprocess.CompletedProcess, message: str) -> None:
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uavmon-fly: error: ") and message in lines[0], lines


@pytest.mark.parametrize(("args", "message"), [
    (["--mock", "--gcs", "udpin:14550"], "--gcs: bad connection string 'udpin:14550': missing host"),
    (["--mock", "--gcs", "udpout:127.0.0.1:0"], "--gcs: bad connection string 'udpout:127.0.0.1:0'"),
    (["--mock", "--gcs", "tcp://127.0.0.1:5760"], "--gcs: bad connection string"),
    (["--mock", "--gcs", "/dev/ttyUSB0,57600"], "--gcs: the mock vehicle cannot serve a serial port"),
    (["--mock", "--gcs", "udpbcast:127.0.0.1:14550"], "--gcs: the mock vehicle cannot serve udpbcast:"),
    (["--mock", "--gcs", "udpout:127.0.0.1:14550", "--gcs", "udpout:localhost:14550"],
     "--gcs: 'udpout:localhost:14550' is given twice"),
    (["--connect", "udpin:0.0.0.0:14550", "--gcs", "udpout:127.0.0.1:14550"],
     "--gcs is for --mock; to share a real vehicle between uavmon and a ground station, fan its link out "
     "with MAVProxy (--out) or mavlink-router"),
])
@pytest.mark.slow
def test_bad_gcs_options_are_one_line_and_exit_2(args, message):
    one_line_exit_2(run_fly(*args), message)


@pytest.mark.slow
def test_a_gcs_port_already_in_use_is_the_users_input(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        port = busy.getsockname()[1]
        done = run_fly("--mock", "--dataset", "zebra:animals=100", "--hours", "1", "--area-km", "10",
                       "--gcs", f"udpin:127.0.0.1:{port}")
    one_line_exit_2(done, f"--gcs udpin:127.0.0.1:{port}: cannot bind")


@pytest.mark.slow
def test_a_vehicle_shared_through_mavproxy_out_flies_while_a_gcs_with_its_own_id_watches(tmp_path):
    """The README's recipe for a real vehicle: MAVProxy copies everything the vehicle sends to
    every --out, so uavmon hears the watcher's replies too, and must (and does) ignore them."""
    vehicle = MockProcess("--autopilot", "ardupilot", "--speedup", "500", "--link", "tcpin:127.0.0.1:0",
                          "--companion-link", "udpin:127.0.0.1:0")
    watcher = Watcher("udpin:127.0.0.1:0", source_system=254)
    uavmon_port = free_udp_port()
    mavproxy = process = None
    try:
        master, heads = vehicle.connect_strings()
        mavproxy = subprocess.Popen(
            [sys.executable, "-m", "MAVProxy.mavproxy", "--master", master, "--out",
             f"udp:127.0.0.1:{watcher.port}", "--out", f"udp:127.0.0.1:{uavmon_port}", "--daemon",
             "--state-basedir", str(tmp_path / "mavproxy"), "--default-modules", ""],
            cwd=tmp_path, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        tlog = tmp_path / "uavmon.tlog"
        process, out = fly(tmp_path, "--connect", f"udpin:127.0.0.1:{uavmon_port}", "--heads-connect", heads,
                           "--origin", "0.2930,36.8990", *FLIGHT[:-2], "--tlog", str(tlog))
        watcher.expect("a heartbeat armed in AUTO", lambda m: m.get_type() == "HEARTBEAT"
                       and m.custom_mode == ARDUCOPTER_AUTO and m.base_mode & ARMED)
        mission = watcher.download_mission()
        assert all(item.target_system == 254 for item in mission) and len(mission) >= 2
        ack = watcher.command(CMD_GET_HOME_POSITION)
        assert (ack.result, ack.target_system) == (mavlink.MAV_RESULT_ACCEPTED, 254)
        assert process.popen.poll() is None, "the flight ended before the watcher had seen it"
        finish(process, out)
    finally:
        if process is not None:
            process.kill()
        if mavproxy is not None:
            stop(mavproxy)
        vehicle.kill()
        watcher.close()
    from_vehicle = [m for m in tlog_messages(tlog) if m.get_srcSystem() == 1]
    # The copy reached uavmon (that is what MAVProxy --out does), addressed to 254: ignored.
    theirs = [m for m in from_vehicle if m.get_type() == "COMMAND_ACK" and m.command == CMD_GET_HOME_POSITION]
    assert theirs and all(m.target_system == 254 for m in theirs)


SITL_INSTANCE = 9  # TCP 5850 (SERIAL0) and 5852 (SERIAL1)


@pytest.mark.skipif(not os.environ.get("ARDUPILOT_SITL"), reason="ARDUPILOT_SITL (arducopter) is not set")
def test_on_arducopter_sitl_two_gcs_called_255_190_on_two_ports_get_their_own_replies(tmp_path):
    """What the mock's per-link replies stand for, seen on the firmware: run under
    `flock /work/sitl.lock` on a shared machine."""
    binary = Path(os.environ["ARDUPILOT_SITL"])
    defaults = binary.resolve().parents[3] / "Tools/autotest/default_params/copter.parm"
    command = [str(binary), "--model", "+", "--speedup", "1", "-I", str(SITL_INSTANCE), "--defaults",
               str(defaults), "-w", "--home", "0.29,36.90,1800,0"]
    sitl = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = 5760 + 10 * SITL_INSTANCE
    watchers: list[Watcher] = []
    try:
        for port in (base, base + 2):  # SERIAL0 first: SITL boots once something connects there
            watchers.append(Watcher(f"tcp:127.0.0.1:{port}", retries=30))  # it may not listen yet
        serial0, serial1 = watchers
        serial1.expect("the vehicle's heartbeat", lambda m: m.get_type() == "HEARTBEAT")
        ack = serial1.command(CMD_GET_HOME_POSITION)
        assert (ack.target_system, ack.target_component) == (255, 190)
        serial1.download_mission()  # right after boot ArduPilot may say 0 items: it is the answer that counts
        # SERIAL0 (uavmon's port) asks for something of its own: what came before, it has now.
        serial0.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        heard = [m.get_type() for m in serial0.heard if m.get_srcSystem() == 1]
        assert not [m for m in serial0.of_type("COMMAND_ACK") if m.command == CMD_GET_HOME_POSITION]
        assert "MISSION_COUNT" not in heard and "MISSION_ITEM_INT" not in heard
    finally:
        for watcher in watchers:
            watcher.close()
        sitl.terminate()
        sitl.wait(SAFETY_S)
