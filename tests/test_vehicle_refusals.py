"""What the vehicle refuses, seen from the product: a wrong or missing signing key cannot
upload or arm, the vehicle's fence and altitude limit reach the user as one line, and a dead
link sets off the vehicle's own GCS-loss failsafe while the ground station notices in 3 s."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading
import time
from contextlib import ExitStack
from pathlib import Path

import pytest

from sitl_mock import MockVehicle, Timing
from sitl_mock.lossy_proxy import LossyProxy
from sitl_mock.raw_gcs import waypoints
from uavmon.mavlink import (
    CommandRejected,
    FlightMode,
    LinkTimeout,
    MissionTransferFailed,
    TransferSettings,
    Vehicle,
)
from uavmon.mavlink.commands import CommandSettings
from uavmon.mavlink.signing import parse_key_hex

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]
REPO_ROOT = Path(__file__).resolve().parents[1]
TSP_WAYPOINTS = REPO_ROOT / "missions" / "tsp_4x4_nanyuki.waypoints"
FILE_HOME = (0.6321352, 36.5621095, 1800.0)  # the home line of that file
KEY_HEX = "3c" * 16 + "a7" * 16
WRONG_HEX = "3c" * 16 + "a7" * 15 + "a8"


def uavmon(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=REPO_ROOT, env=env,
                          capture_output=True, text=True, timeout=40)


def assert_no_key(text: str) -> None:
    for key in (KEY_HEX, WRONG_HEX):
        assert key not in text.lower() and key[:16] not in text.lower()


def wrong_key_from_the_command_line(connect: str) -> None:
    wrong = uavmon("mission", "upload", str(TSP_WAYPOINTS), "--connect", connect, "--timeout", "2",
                   "--signing-key", WRONG_HEX)
    assert wrong.returncode == 1 and "Traceback" not in wrong.stderr
    last = wrong.stderr.strip().splitlines()[-1]
    assert last.startswith(f"uavmon: error: no heartbeat from a vehicle on {connect} within 2 s; ")
    assert "had a wrong signature (is the key the vehicle's?)" in last
    assert_no_key(wrong.stderr + wrong.stdout)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_wrong_or_missing_key_cannot_upload_a_mission_or_arm(flavour, caplog):
    caplog.set_level(logging.DEBUG)
    key = parse_key_hex(KEY_HEX)
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=flavour, speedup=20, prearm_s=0.2,
                     signing_key=KEY_HEX) as mock:
        connect = f"udpout:127.0.0.1:{mock.port()}"
        before = mock.mission_items()
        if flavour == "ardupilot":  # the command line's side, once
            wrong_key_from_the_command_line(connect)
        # A ground station without the key sees the vehicle but is refused, and told why.
        quick = dict(transfer=TransferSettings(0.25), command_settings=CommandSettings(timeout_s=0.25))
        with Vehicle.connect(connect, timeout_s=10, **quick) as stranger:
            # (connect's own requests were refused just now: the upload's refusal is explained too)
            with pytest.raises(MissionTransferFailed, match="Rejected unsigned MISSION_COUNT"):
                stranger.upload_mission(waypoints(mock.home, 5))
            time.sleep(1.0)  # connect's own commands may have been refused within the second
            with pytest.raises((CommandRejected, LinkTimeout), match="Rejected unsigned COMMAND_LONG"):
                stranger.arm(timeout_s=3)
        assert mock.mission_items() == before and not mock.armed

        # The signed ground station is obeyed.
        with Vehicle.connect(connect, timeout_s=10, signing_key=key) as owner:
            owner.upload_mission(waypoints(mock.home, 5), verify=True)
            owner.arm(timeout_s=20)
        assert mock.armed and len(mock.mission_items()) == 5 + (flavour == "ardupilot")
    assert_no_key(caplog.text)


@pytest.mark.parametrize("limit, expected", [
    (["--alt-limit", "60"], "Mission item 1 above altitude limit 60 m"),
    (["--fence", "0.60,36.53;0.60,36.59;0.66,36.59;0.66,36.53"], "Mission item 4 outside"),
])
def test_the_vehicles_fence_and_altitude_limit_reach_the_user_as_one_line(limit, expected):
    """The file passes uavmon's own checks (100 m < 120 m, inside its network); the vehicle,
    with a lower limit or a smaller fence, refuses it. ArduPilot numbers from its home item."""
    option, value = limit
    kwargs = {"alt_limit_m": float(value)} if option == "--alt-limit" else \
        {"fence": [tuple(float(c) for c in p.split(",")) for p in value.split(";")]}
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=20, home=FILE_HOME,
                     **kwargs) as mock:
        run = uavmon("mission", "upload", str(TSP_WAYPOINTS), "--connect", f"udpout:127.0.0.1:{mock.port()}")
        assert mock.mission_items()[1:] == []
    assert run.returncode == 1 and "Traceback" not in run.stderr
    last = run.stderr.strip().splitlines()[-1]
    assert last.startswith("uavmon: error: upload of 20 mission items failed: the vehicle answered "
                           "MAV_MISSION_DENIED at item ")
    assert f"(the vehicle said: {expected}" in last
    # ArduPilot writes items as they arrive, so the ground station puts the old list back.
    assert last.endswith("the previous mission (0 items) was restored on the vehicle and read back")


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_dead_link_is_noticed_in_3_s_and_the_vehicle_fails_safe_as_its_firmware_does(flavour):
    with ExitStack() as stack:
        mock = stack.enter_context(MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=flavour, speedup=50,
                                               prearm_s=0.2, timing=Timing(failsafe_floor_s=0.6)))
        proxy = stack.enter_context(LossyProxy(("127.0.0.1", mock.port())))
        vehicle = stack.enter_context(Vehicle.connect(f"udpout:127.0.0.1:{proxy.port}", timeout_s=10))
        far = [*waypoints(mock.home, 2, alt=20.0, step_deg=0.02)]
        vehicle.upload_mission(far)
        vehicle.start_mission()
        assert mock.wait_for(lambda v: v.position_enu()[2] > 5, 10)
        lost = threading.Event()
        vehicle.link.on_lost(lost.set)
        cut = time.monotonic()
        proxy.cut()
        assert lost.wait(5) and time.monotonic() - cut <= 3.3  # no vehicle time comes: wall fallback
        assert not vehicle.connected
        assert mock.wait_for(lambda v: v.mode == v.flavour.rtl_mode, 15)  # PX4 holds first, then returns
        proxy.mend()
        vehicle.telemetry.wait_until(lambda s: s.mode is FlightMode.RTL, 10, "the vehicle's RTL seen again",
                                     fail_on_loss=False)
        assert vehicle.connected
