"""The closed loop when the link is bad or the vehicle goes away, as a user runs it: through
the lossy proxy at 10 % loss (signed), across a link cut long enough for the vehicle's
GCS-loss failsafe, and across a vehicle killed mid-flight and restarted with its mission
store. Every time the flight completes and the heads' and the loop's event ids are the
same set, none counted twice."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest

from sitl_mock import free_tcp_port, free_udp_port
from sitl_mock.lossy_proxy import REVERSE, LossyProxy, nth_message
from tests.processes import MockProcess, Process

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]
HOME = "0.2930,36.8990"  # the mock's default home is the network's centre
SCENARIO = ["--origin", HOME, "--dataset", "zebra:animals=100", "--hours", "1", "--area-km", "10",
            "--margin", "40", "--planner", "mdp"]
KEY = "9e" * 20 + "41" * 12


def start_mock(*args: str) -> tuple[MockProcess, list[int]]:
    mock = MockProcess("--speedup", "500", "--home", f"{HOME},1800", *args)
    assert len(mock.ports()) == 2, mock.first_line
    return mock, mock.ports()


def completed_once_each(json_path: Path) -> dict:
    [result] = json.loads(json_path.read_text())
    flight = result["flight"]
    assert result["runs"] == 1 and not result["partial"] and flight["runs_completed"] == 1, flight
    [events] = flight["events"]
    assert events["handed_over_ids"] == events["counted_ids"], events  # the same set of ids
    assert events["counted_twice"] == 0 and events["lost"] == 0 and events["counted_not_handed_over"] == 0
    assert events["handed_over"] == result["events_collected"]["mean"] > 0
    assert [r["identical"] for r in flight["readback"]] == [True]
    return flight


def restartable_vehicle(autopilot: str, link: str, store: Path) -> tuple[tuple[str, ...], str, int]:
    """The mock's arguments on fixed ports (a restart comes back on them, with `store`), the
    loop's connection string and the heads' port."""
    gcs_port = free_udp_port() if link == "udp" else free_tcp_port()
    heads_port = free_udp_port()
    vehicle_args = ("--autopilot", autopilot, "--mission-store", str(store), "--link",
                    f"{link}in:127.0.0.1:{gcs_port}", "--companion-link", f"udpin:127.0.0.1:{heads_port}")
    connect = f"udpout:127.0.0.1:{gcs_port}" if link == "udp" else f"tcp:127.0.0.1:{gcs_port}"
    return vehicle_args, connect, heads_port


def fly_through(connect: str, heads_port: int, out: Path, *extra: str) -> Process:
    return Process("uavmon.cli.fly", "--connect", connect, "--heads-connect",
                   f"udpout:127.0.0.1:{heads_port}", *SCENARIO, *extra, "--json", str(out))


def the_recovery(code: int, stderr: str, out: Path) -> tuple[dict, dict]:
    """The flight of a run that completed once, and its one recovery."""
    assert code == 0, (stderr, out.read_text() if out.exists() else "")
    flight = completed_once_each(out)
    [recovery] = flight["recoveries"]
    return flight, recovery


def test_through_the_lossy_proxy_at_10_percent_loss_signed(tmp_path):
    out, tlog = tmp_path / "fly.json", tmp_path / "flight.tlog"
    fly = Process("uavmon.cli.fly", "--mock", "--speedup", "500", *SCENARIO[2:], "--mock-faults", "loss=0.1",
                  "--item-timeout", "0.05", "--signing-key", KEY, "--tlog", str(tlog), "--json", str(out))
    code, stdout, stderr = fly.finish()
    assert code == 0, stderr
    assert "through a lossy radio (loss 10 %, both ways)" in stderr
    flight = completed_once_each(out)
    radio = flight["radio"]
    for link in ("gcs", "heads"):
        for direction in ("forward", "reverse"):
            stats = radio[link][direction]
            assert 0.05 < stats["dropped"] / stats["received"] < 0.15, radio
    assert flight["retries"] > 0
    for text in (stdout, stderr, out.read_text()):
        assert KEY not in text.lower() and KEY[:16] not in text.lower()
    assert bytes.fromhex(KEY) not in tlog.read_bytes() and KEY.encode() not in tlog.read_bytes()


def test_a_link_cut_past_the_failsafe_pauses_the_flight_which_then_resumes(tmp_path):
    mock, (gcs_port, heads_port) = start_mock("--autopilot", "ardupilot", "--link", "udpin:127.0.0.1:0",
                                              "--companion-link", "udpin:127.0.0.1:0")
    out = tmp_path / "fly.json"
    try:
        with LossyProxy(("127.0.0.1", gcs_port)) as radio:
            fly = fly_through(f"udpout:127.0.0.1:{radio.port}", heads_port, out)
            fly.wait_line("connected to ArduPilot")
            time.sleep(3.0)
            radio.cut()  # out of radio range for 5 s: the vehicle's GCS failsafe sends it home
            cut_at = time.monotonic()
            time.sleep(5.0)
            radio.mend()
            code, _, stderr = fly.finish()
    finally:
        mock.kill()
    flight, recovery = the_recovery(code, stderr, out)
    assert fly.wait_line("vehicle heartbeat lost", 0) - cut_at <= 3.2
    assert not recovery["rebooted"] and recovery["mission_on_board"] and not recovery["resumed_in_place"]
    assert flight["reseats"] == 1  # it had gone into RTL: put back on its way


@pytest.mark.parametrize("autopilot, link, down_s, noticed", [
    # down longer than the heartbeat timeout, and than the heartbeat timeout plus a restart (a
    # dead vehicle's clock stops, so its loss is seen 3 s of wall time after its last heartbeat)
    ("px4", "udp", 4.0, "vehicle heartbeat lost"),
    # back before that, on a new TCP connection: its clock starting again tells
    ("ardupilot", "tcp", 0.1, "the vehicle rebooted"),
])
def test_a_vehicle_killed_mid_flight_and_restarted_with_its_store_is_rejoined(autopilot, link, down_s,
                                                                             noticed, tmp_path):
    out = tmp_path / "fly.json"
    vehicle_args, connect, heads_port = restartable_vehicle(autopilot, link, tmp_path / "vehicle.json")
    mock, _ = start_mock(*vehicle_args)
    try:
        fly = fly_through(connect, heads_port, out, "--reconnect-timeout", "30")
        fly.wait_line("connected to")
        time.sleep(3.5)
        mock.kill(signal.SIGKILL)  # no goodbye: the process is gone mid-flight
        killed_at = time.monotonic()
        time.sleep(down_s)
        mock, _ = start_mock(*vehicle_args)  # the same vehicle, rebooted, its mission from the store
        code, _, stderr = fly.finish()
    finally:
        mock.kill()
    flight, recovery = the_recovery(code, stderr, out)
    assert fly.wait_line(noticed, 0) - killed_at <= 3.2
    # (the kill may fall between a write stored and its ACK: then the list on board is that write's)
    assert recovery["rebooted"] and recovery["mission_on_board"] and not recovery["resumed_in_place"]
    assert flight["reseats"] == 1 and flight["late_arrivals"] >= 1  # it took off again from home


@pytest.mark.parametrize("autopilot, link", [("px4", "udp"), ("ardupilot", "tcp")])
def test_a_vehicle_that_lost_power_after_storing_a_write_but_before_its_ack_is_found_holding_it(
        autopilot, link, tmp_path):
    # The firmware writes a list to storage, then acknowledges it: power lost in between
    # leaves the loop without the ACK and the vehicle, rebooted, with the new list.
    out = tmp_path / "fly.json"
    vehicle_args, connect, heads_port = restartable_vehicle(autopilot, link, tmp_path / "vehicle.json")
    mock, _ = start_mock(*vehicle_args, "--power-cut-after-write", "5")
    try:
        fly = fly_through(connect, heads_port, out, "--reconnect-timeout", "30")
        assert mock.popen.wait(60) == 0
        assert "power cut after storing mission write 5, before its ACK" in mock.stderr()
        fly.wait_line("vehicle heartbeat lost")  # away past the timeout: the write is not simply tried again
        mock, _ = start_mock(*vehicle_args)  # rebooted, its mission from the store
        code, stdout, stderr = fly.finish()
    finally:
        mock.kill()
    flight, recovery = the_recovery(code, stderr, out)
    assert recovery["rebooted"] and not recovery["resumed_in_place"], (recovery, stderr[-2000:])
    assert "EOF on TCP socket" not in stdout and "Attempting reconnect" not in stdout  # stdout: results
    assert recovery["mission_on_board"] is True
    # PX4's whole-list upload is found by the recovery; an ArduPilot partial write whose ACK
    # was lost is mostly settled before that, by reading its item back once the vehicle
    # answers again (None: no write was under way by then)
    assert recovery["last_write_landed"] in ((True,) if autopilot == "px4" else (True, None))
    assert flight["reseats"] == 1


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_a_write_whose_ack_the_radio_lost_is_found_on_board_and_the_flight_goes_on(autopilot, tmp_path):
    mock, (gcs_port, heads_port) = start_mock("--autopilot", autopilot, "--no-gcs-failsafe", "--link",
                                              "udpin:127.0.0.1:0", "--companion-link", "udpin:127.0.0.1:0")
    out = tmp_path / "fly.json"
    try:
        with LossyProxy(("127.0.0.1", gcs_port)) as radio:
            radio.cut_at(REVERSE, nth_message("MISSION_ACK", 6))  # the write is stored, its ACK lost
            fly = fly_through(f"udpout:127.0.0.1:{radio.port}", heads_port, out)
            assert radio.wait_cut(60)
            time.sleep(5.0)  # past the heartbeat timeout: the write is not simply tried again
            radio.mend()
            code, _, stderr = fly.finish()
    finally:
        mock.kill()
    flight, recovery = the_recovery(code, stderr, out)
    assert not recovery["rebooted"] and recovery["mission_on_board"] and recovery["last_write_landed"]
    assert recovery["resumed_in_place"] and flight["reseats"] == 0  # on its way already: not sent again
    if autopilot == "ardupilot":  # [takeoff, speed, start] and one waypoint per decision, none twice
        assert flight["readback"] == [{"items": 3 + flight["decisions"]["mean"], "identical": True}]
