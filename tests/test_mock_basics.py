"""The mock's identity, telemetry and mission round trip, seen by a raw pymavlink GCS."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sitl_mock import MockVehicle
from sitl_mock.raw_gcs import RawGcs, waypoints

REPO_ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.timeout(30)


PX4_AUTO_LOITER = (3 << 24) | (4 << 16)


@pytest.mark.parametrize(("flavour", "autopilot", "mode"),
                         [("ardupilot", 3, 0), ("px4", 12, PX4_AUTO_LOITER)])
def test_heartbeat_identity_and_capabilities(flavour: str, autopilot: int, mode: int) -> None:
    with MockVehicle(autopilot=flavour, speedup=10) as v:
        gcs = RawGcs(v.port())
        hb = gcs.wait("HEARTBEAT", where=lambda m: m.get_srcSystem() == 1)
        assert hb is not None and hb.get_srcComponent() == 1
        assert (hb.type, hb.autopilot, hb.custom_mode) == (2, autopilot, mode)
        assert hb.base_mode & 1  # custom mode enabled
        assert gcs.command(512, 148) == 0  # REQUEST_MESSAGE AUTOPILOT_VERSION
        version = gcs.wait("AUTOPILOT_VERSION")
        assert version is not None
        for bit in (4, 8, 8192, 16384, 32768):  # MISSION_INT, COMMAND_INT, MAVLINK2, FENCE, RALLY
            assert version.capabilities & bit
        assert gcs.command(31000) == 3  # an unknown command: UNSUPPORTED, not silence
        gcs.close()


def test_ardupilot_streams_stay_off_until_asked_and_px4_streams_at_boot() -> None:
    with MockVehicle(autopilot="ardupilot", speedup=20) as ap, MockVehicle(autopilot="px4", speedup=20) as px:
        ap_gcs, px_gcs = RawGcs(ap.port()), RawGcs(px.port())
        assert px_gcs.wait("GLOBAL_POSITION_INT", timeout=2) is not None
        assert ap_gcs.wait("GLOBAL_POSITION_INT", timeout=0.5) is None
        ap_gcs.mav.request_data_stream_send(1, 1, 6, 4, 1)  # POSITION at 4 Hz
        pos = ap_gcs.wait("GLOBAL_POSITION_INT", timeout=2)
        assert pos is not None and abs(pos.lat / 1e7 - ap.home[0]) < 1e-6
        assert ap_gcs.command(511, 2, 200_000) == 0  # SET_MESSAGE_INTERVAL SYSTEM_TIME 5 Hz
        first = ap_gcs.wait("SYSTEM_TIME", timeout=2)
        second = ap_gcs.wait("SYSTEM_TIME", timeout=2)
        assert first is not None and second is not None
        # 5 Hz on the simulated clock: 200 ms of vehicle time between messages
        assert second.time_boot_ms - first.time_boot_ms == pytest.approx(200, abs=60)
        ap_gcs.close()
        px_gcs.close()


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_upload_download_round_trip_and_home_at_seq0(flavour: str) -> None:
    with MockVehicle(autopilot=flavour, speedup=10) as v:
        gcs = RawGcs(v.port())
        items = waypoints(v.home, 8, with_home=flavour == "ardupilot")
        assert gcs.upload(items) == 0
        back = gcs.download()
        assert back is not None and len(back) == 8
        if flavour == "ardupilot":
            assert (back[0].command, back[0].frame, back[0].x) == (16, 0, round(v.home[0] * 1e7))
        for sent, got in zip(items, back, strict=True):
            assert (got.seq, got.command, got.x, got.y) == (sent.seq, sent.command, sent.x, sent.y)
            assert got.z == sent.z
        gcs.close()


def test_cli_prints_where_it_listens_and_stops_on_sigterm() -> None:
    env = {"PYTHONPATH": str(REPO_ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "sitl_mock", "--link", "udpin:127.0.0.1:0", "--link",
                             "tcpin:127.0.0.1:0", "--autopilot", "ardupilot", "--speedup", "5"],
                            cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert "ardupilot vehicle sysid 1 on udpin:127.0.0.1:" in line and "tcpin:127.0.0.1:" in line
        port = int(line.split("udpin:127.0.0.1:")[1].split(",")[0])
        gcs = RawGcs(port)
        assert gcs.wait("HEARTBEAT") is not None
        gcs.close()
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err


@pytest.mark.parametrize("argv", [["--link", "serial:/dev/x:1"], ["--speedup", "0"], ["--home", "91,0,0"],
                                  ["--sysid", "0"], ["--signing-key", "zz"], ["--autopilot", "inav"]])
@pytest.mark.slow
def test_cli_bad_options_one_line_exit_2(argv: list[str]) -> None:
    env = {"PYTHONPATH": str(REPO_ROOT)}
    done = subprocess.run([sys.executable, "-m", "sitl_mock", *argv], cwd=REPO_ROOT, env=env,
                          capture_output=True, text=True, timeout=20)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sitl_mock: error:") and "Traceback" not in done.stderr
