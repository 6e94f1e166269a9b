"""MAVSDK as a ground station sees the same vehicle on ArduCopter SITL and on the mock.

The same session (healthy, upload 12 items, arm, `Action.takeoff`, `MissionRaw.start_mission`,
progress to the end, disarm after landing) is flown by MAVSDK against the firmware, whose
record is kept in tests/fixtures/mavsdk/arducopter_12_items.json, and against the mock in CI.
With ARDUPILOT_SITL set, the SITL test flies it again and requires the firmware to give the
recorded answers (MAVSDK_RECORD=1 rewrites the fixture from that run instead).
"""

from __future__ import annotations

import json
import math
import os
import re
import socket
import subprocess
from importlib.metadata import version
from pathlib import Path

import pytest
from mavsdk_session import SessionRecord, mission_items, run_session, running_mock

from sitl_mock.ardupilot_sitl import SitlUnavailable, running_sitl

FIXTURE = Path(__file__).parent / "fixtures" / "mavsdk" / "arducopter_12_items.json"
SITL_SPEEDUP = 10.0
MOCK_SPEEDUP = 20.0
STEPS = ["connect", "request_streams", "healthy", "upload_mission", "set_takeoff_altitude", "arm", "takeoff",
         "climbed", "start_mission", "disarmed_after_landing", "settled_after_disarm"]


def firmware_record() -> SessionRecord:
    return SessionRecord.from_json(json.loads(FIXTURE.read_text())["session"])


def mission_as_lists() -> list[list]:
    """The flown mission as JSON keeps it (NaN as null)."""
    return [[i.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2, i.param3,
             None if math.isnan(i.param4) else i.param4, i.x, i.y, i.z, i.mission_type]
            for i in mission_items()]


def summary(record: SessionRecord) -> dict:
    """What must agree between two vehicles: each step's outcome, the progress MAVSDK
    reported in order, and whether the vehicle ended disarmed."""
    return {"steps": [(s.name, s.ok) for s in record.steps], "progress": record.progress,
            "armed_at_end": record.armed_at_end}


def assert_flew_to_the_end(record: SessionRecord) -> None:
    failed = [s for s in record.steps if not s.ok]
    assert not failed, f"{failed[0].name}: {failed[0].error}; vehicle said {record.texts[-5:]}"
    assert [s.name for s in record.steps] == STEPS
    assert record.armed_at_end is False
    total = len(mission_items())
    assert record.progress and all(t == total for _, t in record.progress), record.progress
    assert max(c for c, _ in record.progress) >= total - 1, record.progress


@pytest.fixture(scope="module")
def mock_record() -> SessionRecord:
    with running_mock(MOCK_SPEEDUP) as address:
        return run_session(address, timeout_s=120)


@pytest.mark.timeout(180)
@pytest.mark.slow
def test_mavsdk_flies_the_12_items_on_the_mock_to_the_disarm(mock_record: SessionRecord) -> None:
    assert_flew_to_the_end(mock_record)
    assert summary(mock_record)["steps"] == summary(firmware_record())["steps"]
    assert mock_record.armed_at_end == firmware_record().armed_at_end
    assert mock_record.modes == firmware_record().modes  # STABILIZED, GUIDED (OFFBOARD), AUTO (MISSION)


@pytest.mark.timeout(180)
@pytest.mark.slow
def test_mavsdk_progress_on_the_mock_equals_the_firmware_recording(mock_record: SessionRecord) -> None:
    assert_flew_to_the_end(mock_record)
    firmware = firmware_record()
    assert summary(mock_record) == summary(firmware), (f"progress: mock {mock_record.progress}, firmware "
                                                       f"{firmware.progress}; wire: mock {mock_record.wire}")


@pytest.mark.timeout(120)
def test_a_refused_upload_is_reported_with_mavsdks_error_and_the_session_stops() -> None:
    with running_mock(MOCK_SPEEDUP, "--alt-limit", "10") as address:  # the mission flies at 20 m
        record = run_session(address, timeout_s=60)
    assert [(s.name, s.ok) for s in record.steps] == [("connect", True), ("request_streams", True),
                                                      ("healthy", True), ("upload_mission", False)]
    assert record.steps[-1].error == "DENIED (upload_mission())"
    assert record.armed_at_end is False and "Mission item 1 above altitude limit 10 m" in record.texts


@pytest.mark.slow
def test_no_vehicle_is_a_failed_connect_step_not_an_exception() -> None:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    record = run_session(f"tcp:127.0.0.1:{port}", timeout_s=2)
    assert [(s.name, s.ok) for s in record.steps] == [("connect", False)]
    assert record.steps[0].error == f"no autopilot on tcpout://127.0.0.1:{port} within 2 s"
    assert record.progress == [] and record.armed_at_end is None


def test_the_recording_is_a_firmware_session_of_this_mission() -> None:
    data = json.loads(FIXTURE.read_text())
    assert data["mission"] == mission_as_lists(), "the mission changed: record the firmware again"
    record = firmware_record()
    assert_flew_to_the_end(record)
    assert record.progress[-2:] == [(12, 12), (0, 12)]  # reached the RTL, then reset on disarm
    assert any("ArduPilot Ready" in text for text in record.texts)  # the firmware, not the mock


@pytest.mark.timeout(600)
def test_mavsdk_on_arducopter_sitl_gives_the_recorded_answers() -> None:
    try:
        with running_sitl("copter", speedup=SITL_SPEEDUP,
                          instance=int(os.environ.get("SITL_INSTANCE", "6"))) as sitl:
            record = run_session(sitl.connection, timeout_s=300, check=sitl.check)
            sitl.check()
    except SitlUnavailable as why:
        pytest.skip(str(why))
    assert_flew_to_the_end(record)
    if os.environ.get("MAVSDK_RECORD"):
        save_fixture(record)
    recorded = firmware_record()
    assert summary(record) == summary(recorded), f"now {record.progress}, recorded {recorded.progress}"


def save_fixture(record: SessionRecord) -> None:
    """The run as the CI fixture, with what produced it (firmware version and source commit)."""
    source = Path(os.environ["ARDUPILOT_SITL"]).resolve().parents[3]
    commit = subprocess.run(["git", "-C", str(source), "rev-parse", "--short=10", "HEAD"],
                            capture_output=True, text=True, check=False).stdout.strip()
    found = re.search(r'THISFIRMWARE\s+"([^"]+)"', (source / "ArduCopter" / "version.h").read_text())
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    data = {
        "recorded_with": {"firmware": found.group(1) if found else "ArduCopter (version unknown)",
                          "ardupilot_commit": commit or "unknown", "sitl": "--model + -w",
                          "speedup": SITL_SPEEDUP, "home": "0.29,36.90,1800,0", "defaults": "copter.parm",
                          "mavsdk": f"mavsdk-python {version('mavsdk')}"},
        "mission": mission_as_lists(),
        "session": record.to_json(),
    }
    FIXTURE.write_text(json.dumps(data, indent=1) + "\n")
