"""uavmon and the recorded sessions against live ArduPilot SITL (skipped without the binaries).

Set ARDUPILOT_SITL / ARDUPLANE_SITL to the SITL binaries (and hold /work/sitl.lock on a
shared machine: `flock /work/sitl.lock pytest -m sitl`). Each test boots a fresh SITL.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_mock.ardupilot_sitl import speedup_from_env
from sitl_mock.conformance import Session, read_transcript, replay, start_mock, stop_mock
from uavmon.mission.files import read_mission

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(600)]
REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
MISSIONS = sorted(p for p in (REPO / "missions").iterdir() if p.suffix != ".md")
TRANSCRIPTS = sorted((REPO / "tests" / "fixtures" / "sitl").glob("*.json"))



def uavmon(*args: str, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=REPO, env=ENV, capture_output=True,
                          text=True, timeout=timeout)


def upload_and_download(connection: str, mission: Path, out: Path, *verify: str) -> str:
    done = uavmon("mission", "upload", str(mission), "--connect", connection, *verify)
    assert done.returncode == 0, f"upload of {mission.name}: {done.stderr.strip()}"
    done = uavmon("mission", "download", "--connect", connection, "-o", str(out))
    assert done.returncode == 0, f"download of {mission.name}: {done.stderr.strip()}"
    return out.read_text()


def wait_until_armable(connection: str) -> None:
    """As the recorded sessions do: a 3-D fix, the EKF using GPS, pre-arm passing."""
    session = Session.open(connection, speedup_from_env(), heartbeat_timeout_s=60.0)
    try:
        answer = session.run({"id": "ready", "send": None, "expect": "wait", "until": "armable",
                              "timeout_s": 300})
    finally:
        session.close()
    assert answer["reached"], "SITL never became armable"


def test_upload_right_after_boot(sitl_copter, tmp_path):
    """What a user does first: start SITL, upload a mission."""
    mission = REPO / "missions" / "tsp_4x4_nanyuki.waypoints"
    upload_and_download(sitl_copter, mission, tmp_path / "back.waypoints")


@pytest.mark.parametrize("mission", MISSIONS, ids=[p.name for p in MISSIONS])
def test_upload_verified_and_download_match_the_mock(mission, sitl_copter, tmp_path):
    """`uavmon mission upload` (verification on) of a missions/ file on an ArduCopter that is
    ready to fly, then `uavmon mission download`: the same file as the ArduPilot mock gives."""
    wait_until_armable(sitl_copter)
    upload_and_download(sitl_copter, mission, tmp_path / f"sitl{mission.suffix}")
    mock, connection = start_mock("ardupilot", 10.0, "0.29,36.90,1800", tmp_path)
    try:
        upload_and_download(connection, mission, tmp_path / f"mock{mission.suffix}")
    finally:
        stop_mock(mock)
    # The same items; home is each vehicle's own (the firmware's GPS fix is 1800.09 m AMSL where
    # the mock's is its --home exactly: docs/mock.md, "Where the mock departs from the firmware").
    sitl, mock = (read_mission(tmp_path / f"{who}{mission.suffix}") for who in ("sitl", "mock"))
    assert sitl.items == mock.items and sitl.fence == mock.fence
    if sitl.home is not None or mock.home is not None:
        assert abs(sitl.home.x - mock.home.x) <= 10 and abs(sitl.home.y - mock.home.y) <= 10  # 1e-6 deg
        assert abs((sitl.home.alt_amsl_m or 0.0) - (mock.home.alt_amsl_m or 0.0)) < 0.5


def _live(transcript: dict, connection: str) -> tuple[str | None, list]:
    session = Session.open(connection, speedup_from_env(), heartbeat_timeout_s=60.0)
    try:
        firmware = session.firmware()
        return firmware, replay(transcript, session)
    finally:
        session.close()


@pytest.mark.parametrize("path", TRANSCRIPTS, ids=[p.stem for p in TRANSCRIPTS])
def test_the_recorded_session_replays_on_the_firmware(path, request):
    """The firmware still answers as it did when the session was recorded: a newer ArduPilot
    that behaves differently is noticed here (and its transcript is then recorded again)."""
    transcript = read_transcript(path)
    connection = request.getfixturevalue(f"sitl_{transcript['vehicle']}")
    firmware, results = _live(transcript, connection)
    diverging = [r for r in results if r.differences]
    first = diverging[0] if diverging else None
    assert first is None, (f"{len(diverging)} step(s) differ from the recording ({transcript['firmware']}) "
                           f"on {firmware}; the first, {first.id}: " + "; ".join(first.differences))
