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
from sitl_mock.lossy_proxy import LossyProxy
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
            fly = Process("uavmon.cli.fly", "--connect", f"udpout:127.0.0.1:{radio.port}", "--heads-connect",
                          f"udpout:127.0.0.1:{heads_port}", *SCENARIO, "--json", str(out))
            fly.wait_line("connected to ArduPilot")
            time.sleep(3.0)
            radio.cut()  # out of radio range for 5 s: the vehicle's GCS failsafe sends it home
            cut_at = time.monotonic()
            time.sleep(5.0)
            radio.mend()
            code, _, stderr = fly.finish()
    finally:
        mock.kill()
    assert code == 0, (stderr, out.read_text() if out.exists() else "")
    assert fly.wait_line("vehicle heartbeat lost", 0) - cut_at <= 3.2
    flight = completed_once_each(out)
    [recovery] = flight["recoveries"]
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
    store, out = tmp_path / "vehicle.json", tmp_path / "fly.json"
    gcs_port = free_udp_port() if link == "udp" else free_tcp_port()
    heads_port = free_udp_port()
    vehicle_args = ("--autopilot", autopilot, "--mission-store", str(store), "--link",
                    f"{link}in:127.0.0.1:{gcs_port}", "--companion-link", f"udpin:127.0.0.1:{heads_port}")
    mock, _ = start_mock(*vehicle_args)
    connect = f"udpout:127.0.0.1:{gcs_port}" if link == "udp" else f"tcp:127.0.0.1:{gcs_port}"
    try:
        fly = Process("uavmon.cli.fly", "--connect", connect, "--heads-connect",
                      f"udpout:127.0.0.1:{heads_port}", *SCENARIO, "--reconnect-timeout", "30",
                      "--json", str(out))
        fly.wait_line("connected to")
        time.sleep(3.5)
        mock.kill(signal.SIGKILL)  # no goodbye: the process is gone mid-flight
        killed_at = time.monotonic()
        time.sleep(down_s)
        mock, _ = start_mock(*vehicle_args)  # the same vehicle, rebooted, its mission from the store
        code, _, stderr = fly.finish()
    finally:
        mock.kill()
    assert code == 0, (stderr, out.read_text() if out.exists() else "")
    assert fly.wait_line(noticed, 0) - killed_at <= 3.2
    flight = completed_once_each(out)
    [recovery] = flight["recoveries"]
    assert recovery["rebooted"] and recovery["mission_on_board"] and not recovery["resumed_in_place"]
    assert flight["reseats"] == 1 and flight["late_arrivals"] >= 1  # it took off again from home
