"""A vehicle behind a serial telemetry radio (`/dev/ttyUSB0,57600` in the field), here a pty
relayed to the mock vehicle: the link, and a flight, as a user connects them."""

from __future__ import annotations

import json

import pytest

from sitl_mock import MockVehicle
from tests.processes import Process
from tests.serial_radio import SerialRadio
from uavmon.mavlink import Vehicle
from uavmon.mission.items import CMD_NAV_WAYPOINT, MissionItem, encode_deg

pytestmark = pytest.mark.timeout(120)


def test_a_mission_goes_up_and_is_read_back_over_a_serial_radio():
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=20) as mock, \
            SerialRadio(mock.port()) as radio:
        lat, lon = mock.home[0], mock.home[1]
        items = [MissionItem(i, 6, CMD_NAV_WAYPOINT, x=encode_deg(lat + 0.001 * i), y=encode_deg(lon), z=30.0)
                 for i in range(5)]
        with Vehicle.connect(f"{radio.path},57600", timeout_s=15) as vehicle:
            vehicle.wait_until(lambda s: vehicle.link.clock.rate() is not None, 15, "its speedup")
            vehicle.upload_mission(items, verify=True)
            assert vehicle.identity.sysid == 1
        assert len(mock.mission_items()) == 1 + len(items)  # ArduPilot keeps home at seq 0


@pytest.mark.slow
def test_a_flight_over_a_serial_radio(tmp_path, mock_process):
    mock = mock_process("--autopilot", "ardupilot", "--speedup", "1000", "--link", "udpin:127.0.0.1:0",
                        "--companion-link", "udpin:127.0.0.1:0")
    gcs_port, _ = mock.ports()
    _, heads = mock.connect_strings()
    out = tmp_path / "fly.json"
    with SerialRadio(gcs_port) as radio:
        connect = f"{radio.path},57600"
        fly = Process("uavmon.cli.fly", "--connect", connect, "--heads-connect", heads, "--origin",
                      "0.2930,36.8990", "--dataset", "zebra:animals=100", "--hours", "0.5", "--area-km", "10",
                      "--grid", "3", "--margin", "40", "--planner", "greedy", "--json", str(out))
        code, _, stderr = fly.finish()
    assert code == 0, stderr
    assert "connected to ArduPilot (system 1, component 1)" in stderr
    [result] = json.loads(out.read_text())
    flight = result["flight"]
    assert flight["connection"] == connect and result["runs"] == 1 and not result["partial"]
    assert result["visits"]["mean"] >= 3 and flight["offers"] > 0
    assert [r["identical"] for r in flight["readback"]] == [True]
