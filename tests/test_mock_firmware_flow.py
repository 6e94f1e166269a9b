"""The mock's ArduPilot flavour against what ArduCopter 4.7 SITL answered (issue 12).

Each expectation comes from a recorded or probed SITL session (`/work/shared/sitl/` tlogs,
and SITL runs at speedup 10 and 20): the boot stages in vehicle time, the refusal texts and
COMMAND_ACK results, MISSION_CURRENT and MISSION_ITEM_REACHED along a mission. The mock runs
as a user starts it (`python -m sitl_mock`, its own process) and a bare pymavlink ground
station talks to it over UDP on 127.0.0.1. Waits are on messages, never on sleeps.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import threading
import time
from collections.abc import Callable

import pytest

from sitl_mock.raw_gcs import RawGcs
from tests.processes import ENV, REPO_ROOT, mock_and_gcs
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem

pytestmark = pytest.mark.timeout(120)
HOME = (0.29, 36.90, 1800.0)  # the recordings' --home
ARM, SET_MODE, TAKEOFF, MISSION_START = 400, 176, 22, 300
STABILIZE, AUTO, GUIDED = 0, 3, 4
ACCEPTED, DENIED, FAILED = 0, 2, 4
MAV_MISSION_NO_SPACE = 4
PREARM_BIT = mavlink.MAV_SYS_STATUS_PREARM_CHECK
EKF_POS_HORIZ_ABS = 0x10


def mock(*args: str) -> contextlib.AbstractContextManager[RawGcs]:
    """`python -m sitl_mock --autopilot ardupilot ...` and a ground station that has not yet
    waited for anything (the vehicle may still be booting)."""
    return mock_and_gcs("--autopilot", "ardupilot", "--home", ",".join(map(str, HOME)), *args)


def request_all_streams(gcs: RawGcs, hz: int = 4) -> None:
    gcs.mav.request_data_stream_send(1, 1, 0, hz, 1)


def heartbeat(gcs: RawGcs, where: Callable[[mavlink.MAVLink_message], bool], timeout: float = 10.0
              ) -> mavlink.MAVLink_message | None:
    return gcs.wait("HEARTBEAT", timeout, where=lambda m: m.get_srcComponent() == 1 and where(m))


def set_mode(gcs: RawGcs, custom_mode: int) -> int | None:
    return gcs.command(SET_MODE, 1, custom_mode)


def recorded_mission() -> list[MissionItem]:
    """The 6 items of `arducopter-flow.tlog`: home, takeoff to 20 m, DO_CHANGE_SPEED 5 m/s,
    two waypoints 55 m apart, RTL."""
    lat, lon = round(HOME[0] * 1e7), round(HOME[1] * 1e7)
    return [MissionItem(0, 0, 16, x=lat, y=lon, z=HOME[2]),
            MissionItem(1, 3, 22, x=lat, y=lon, z=20.0),
            MissionItem(2, 2, 178, param1=1.0, param2=5.0, param3=-1.0),
            MissionItem(3, 3, 16, x=lat + 5000, y=lon, z=20.0),
            MissionItem(4, 3, 16, x=lat + 5000, y=lon + 5000, z=25.0),
            MissionItem(5, 2, 20)]


@pytest.mark.slow
def test_an_upload_while_booting_gets_no_space_and_succeeds_once_booted() -> None:
    # upload-first-after-wipe-no-space.tlog: HEARTBEAT still MAV_STATE_BOOT, MISSION_COUNT 53 ->
    # MISSION_ACK NO_SPACE and "Only 0 items are supported"; SITL also refused to arm ("Arm:
    # System not initialised", FAILED). A 4 s boot at 1x leaves the test ample time in it.
    with mock("--speedup", "1", "--boot-s", "4", "--ready-s", "6") as gcs:
        first = heartbeat(gcs, lambda m: True)
        assert first is not None and first.system_status == mavlink.MAV_STATE_BOOT, first
        items = recorded_mission()
        assert gcs.upload(items) == MAV_MISSION_NO_SPACE
        assert gcs.command(ARM, 1) == FAILED
        texts = gcs.texts(timeout=0.3)
        assert "Only 0 items are supported" in texts and "Arm: System not initialised" in texts
        assert gcs.wait_booted(timeout=15) is not None
        assert "ArduPilot Ready" in gcs.texts(timeout=0.3)
        assert gcs.upload(items) == ACCEPTED
        assert len(gcs.download() or []) == len(items)


@pytest.mark.slow
def test_position_stays_zero_until_the_gps_fix_then_home_prearm_and_ekf_follow() -> None:
    # SITL (-w, speedups 10 and 20 alike): GPS fix and a position at 10 s, home at 20 s, the
    # pre-arm bit (STABILIZE) at 23.5 s, EKF absolute position at 41.3 s of vehicle time.
    with mock("--speedup", "20", "--ready-s", "41.3") as gcs:
        request_all_streams(gcs)
        order: list[str] = []
        positions: list[tuple[int, int, int]] = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            msg = gcs.wait(["GLOBAL_POSITION_INT", "GPS_RAW_INT", "HOME_POSITION", "SYS_STATUS",
                            "EKF_STATUS_REPORT"], timeout=1.0)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "GLOBAL_POSITION_INT":
                positions.append((msg.time_boot_ms, msg.lat, msg.lon))
                event = "position" if (msg.lat, msg.lon) != (0, 0) else None
            elif kind == "GPS_RAW_INT":
                event = "fix" if msg.fix_type >= 3 else None
            elif kind == "HOME_POSITION":
                event = "home"
            elif kind == "SYS_STATUS":
                event = "prearm" if msg.onboard_control_sensors_health & PREARM_BIT else None
            else:
                event = "ekf" if msg.flags & EKF_POS_HORIZ_ABS else None
            if event is not None and event not in order:
                order.append(event)
            if "ekf" in order:
                break
        assert positions and positions[0][1:] == (0, 0), positions[:3]
        assert set(order) == {"position", "fix", "home", "prearm", "ekf"}, order
        assert order.index("home") > max(order.index("position"), order.index("fix"))
        assert order.index("home") < order.index("prearm") < order.index("ekf"), order
        first_known = next(p for p in positions if p[1:] != (0, 0))
        assert first_known[1:] == (round(HOME[0] * 1e7), round(HOME[1] * 1e7))
        assert all(p[1:] == (0, 0) for p in positions if p[0] < first_known[0])


@pytest.mark.slow
def test_arming_and_mode_refusals_follow_the_firmware() -> None:
    # SITL: "Arm: <sensor check>" before the pre-arm checks pass; GUIDED accepted while disarmed,
    # its failing checks reported at once ("PreArm: Need Position Estimate"), and arming in it
    # refused "Arm: Need Position Estimate"; STABILIZE arms without
    # a position and disarms itself ("Disarming motors"); armed, GUIDED "Mode change to GUIDED
    # failed: requires position" (COMMAND_ACK FAILED). --ready-s 100 at 10x leaves 4 s of wall
    # time between the pre-arm bit (57 s) and the EKF position (100 s).
    with mock("--speedup", "10", "--ready-s", "100") as gcs:
        request_all_streams(gcs)
        assert gcs.command(ARM, 1) == FAILED
        early = [t for t in gcs.texts(timeout=0.3) if t.startswith("Arm: ")]
        assert early and early[0] in ("Arm: System not initialised", "Arm: Accels inconsistent",
                                      "Arm: Gyros inconsistent"), early
        assert gcs.wait_booted() is not None
        assert gcs.wait("SYS_STATUS", 30, where=lambda m: m.onboard_control_sensors_health & PREARM_BIT)
        assert set_mode(gcs, GUIDED) == ACCEPTED  # the checks now fail: reported at once
        assert gcs.wait("STATUSTEXT", 5, where=lambda m: m.text == "PreArm: Need Position Estimate")
        assert gcs.command(ARM, 1) == FAILED
        assert "Arm: Need Position Estimate" in gcs.texts(timeout=0.3)
        assert set_mode(gcs, STABILIZE) == ACCEPTED
        assert gcs.command(ARM, 1) == ACCEPTED
        assert set_mode(gcs, GUIDED) == FAILED
        texts = gcs.texts(timeout=0.3)
        assert "Arming motors" in texts and "Mode change to GUIDED failed: requires position" in texts
        ekf = gcs.wait("EKF_STATUS_REPORT", 5)
        assert ekf is not None and not ekf.flags & EKF_POS_HORIZ_ABS  # it really had no position
        disarmed = heartbeat(gcs, lambda m: not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 40)
        assert disarmed is not None and disarmed.custom_mode == STABILIZE
        assert "Disarming motors" in gcs.texts(timeout=0.5)
        assert gcs.wait("EKF_STATUS_REPORT", 30, where=lambda m: m.flags & EKF_POS_HORIZ_ABS)
        assert set_mode(gcs, GUIDED) == ACCEPTED and gcs.command(ARM, 1) == ACCEPTED


@pytest.mark.slow
def test_auto_disarmed_then_guided_takeoff_and_auto_fly_to_the_rtl_touchdown() -> None:
    # arducopter-flow.tlog: AUTO accepted disarmed ("Mission: 1 Takeoff", MISSION_CURRENT 1/5
    # ACTIVE), arming in AUTO refused "Arm: AUTO mode not armable"; GUIDED (1/5 NOT_STARTED),
    # arm, NAV_TAKEOFF 20 m, AUTO: MISSION_ITEM_REACHED 2 (the takeoff already at height and the
    # DO item after it, in one instant: only the last is sent), 3, 4, then 5 (the RTL) on
    # touchdown, "Disarming motors", MISSION_CURRENT 0/5 COMPLETE still in AUTO.
    with mock("--speedup", "50", "--ready-s", "2") as gcs:
        request_all_streams(gcs, 10)
        assert gcs.wait("EKF_STATUS_REPORT", 30, where=lambda m: m.flags & EKF_POS_HORIZ_ABS)
        assert gcs.upload(recorded_mission()) == ACCEPTED
        current = gcs.wait("MISSION_CURRENT", 10, where=lambda m: m.total == 5)
        assert current is not None and (current.seq, current.mission_state, current.mission_mode) == (0, 2, 0)
        assert set_mode(gcs, AUTO) == ACCEPTED
        current = gcs.wait("MISSION_CURRENT", 10, where=lambda m: m.mission_mode == 1)
        assert current is not None and (current.seq, current.total, current.mission_state) == (1, 5, 3)
        assert gcs.command(ARM, 1) == FAILED
        texts = gcs.texts(timeout=0.3)
        assert "Mission: 1 Takeoff" in texts and "Arm: AUTO mode not armable" in texts
        assert set_mode(gcs, GUIDED) == ACCEPTED
        current = gcs.wait("MISSION_CURRENT", 10, where=lambda m: m.mission_mode == 0)
        assert current is not None and (current.seq, current.mission_state) == (1, 2)
        assert gcs.command(ARM, 1) == ACCEPTED
        assert gcs.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 20) == ACCEPTED
        assert gcs.wait("GLOBAL_POSITION_INT", 30, where=lambda m: m.relative_alt > 19_500)
        assert set_mode(gcs, AUTO) == ACCEPTED
        reached: list[int] = []
        currents: list[tuple[int, int, int]] = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            msg = gcs.wait(["MISSION_ITEM_REACHED", "MISSION_CURRENT", "HEARTBEAT"], timeout=1.0)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ITEM_REACHED":
                reached.append(msg.seq)
            elif msg.get_type() == "MISSION_CURRENT":
                currents.append((msg.seq, msg.mission_state, msg.mission_mode))
            elif msg.get_srcComponent() == 1 and not msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
                assert msg.custom_mode == AUTO
                break
        assert reached == [2, 3, 4, 5], reached
        assert (5, 3, 1) in currents and currents[-1] == (0, 5, 1), currents
        texts = gcs.texts(timeout=0.3)
        assert "Disarming motors" in texts and "Mission: 5 RTL" in texts and "Reached command #3" in texts
        assert "Mission complete" not in " ".join(texts)


def test_mission_start_needs_no_first_item_and_flies_from_the_ground() -> None:
    # SITL: MISSION_START armed in GUIDED on the ground is ACCEPTED and takes off; ArduCopter
    # DENIES a first/last item (handle_MAV_CMD_MISSION_START).
    with mock("--speedup", "50", "--ready-s", "2") as gcs:
        request_all_streams(gcs, 10)
        assert gcs.wait("EKF_STATUS_REPORT", 30, where=lambda m: m.flags & EKF_POS_HORIZ_ABS)
        assert gcs.upload(recorded_mission()) == ACCEPTED
        assert set_mode(gcs, GUIDED) == ACCEPTED and gcs.command(ARM, 1) == ACCEPTED
        assert gcs.command(MISSION_START, 2, 0) == DENIED
        assert gcs.command(MISSION_START, 0, 0) == ACCEPTED
        assert heartbeat(gcs, lambda m: m.custom_mode == AUTO and m.system_status == mavlink.MAV_STATE_ACTIVE)
        assert gcs.wait("MISSION_ITEM_REACHED", 30, where=lambda m: m.seq == 2)



@pytest.mark.slow
def test_a_mission_land_disarms_without_reached_and_the_mission_starts_over() -> None:
    # SITL (probe at 10x): NAV_TAKEOFF disarmed FAILED; MISSION_START disarmed with no mission
    # ACCEPTED (AUTO; "PreArm: Mode requires mission"); armed, AUTO without a mission FAILED
    # "Mode change to AUTO failed: init failed". A mission ending in LAND: REACHED 1, 2, none for
    # the LAND (the land detector disarms first), "Disarming motors", and the mission, reset by
    # the disarm but still running in AUTO, holds item 1 again ("Mission: 1 Takeoff", 1/3 ACTIVE).
    with mock("--speedup", "50", "--ready-s", "2") as gcs:
        request_all_streams(gcs, 10)
        assert gcs.wait("EKF_STATUS_REPORT", 30, where=lambda m: m.flags & EKF_POS_HORIZ_ABS)
        assert set_mode(gcs, GUIDED) == ACCEPTED
        assert gcs.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == FAILED
        assert gcs.command(MISSION_START, 0, 0) == ACCEPTED
        assert heartbeat(gcs, lambda m: m.custom_mode == AUTO)
        assert gcs.wait("STATUSTEXT", 10, where=lambda m: m.text == "PreArm: Mode requires mission")
        assert set_mode(gcs, GUIDED) == ACCEPTED and gcs.command(ARM, 1) == ACCEPTED
        assert set_mode(gcs, AUTO) == FAILED
        assert "Mode change to AUTO failed: init failed" in gcs.texts(timeout=0.3)
        lat, lon = round(HOME[0] * 1e7), round(HOME[1] * 1e7)
        assert gcs.upload([MissionItem(0, 0, 16, x=lat, y=lon, z=HOME[2]),
                           MissionItem(1, 3, 22, x=lat, y=lon, z=10.0),
                           MissionItem(2, 3, 16, x=lat + 3000, y=lon, z=10.0),
                           MissionItem(3, 3, 21, x=lat + 3000, y=lon, z=0.0)]) == ACCEPTED
        assert gcs.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == ACCEPTED
        assert gcs.wait("GLOBAL_POSITION_INT", 30, where=lambda m: m.relative_alt > 9_500)
        assert set_mode(gcs, AUTO) == ACCEPTED
        reached: list[int] = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            msg = gcs.wait(["MISSION_ITEM_REACHED", "HEARTBEAT"], timeout=1.0)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ITEM_REACHED":
                reached.append(msg.seq)
            elif msg.get_srcComponent() == 1 and not msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
                break
        assert reached == [1, 2], reached
        current = gcs.wait("MISSION_CURRENT", 10, where=lambda m: m.seq == 1)
        assert current is not None
        assert (current.total, current.mission_state, current.mission_mode) == (3, 3, 1)
        texts = gcs.texts(timeout=0.3)
        assert "Mission: 1 Takeoff" in texts[texts.index("Disarming motors"):], texts


@pytest.mark.timeout(90)
@pytest.mark.slow
def test_mavsdk_sees_a_12_item_mission_through_its_rtl_as_on_the_firmware() -> None:
    # Issue 12: MAVSDK flying a 12-item mission on SITL reports progress 12/12 at the final RTL
    # (its MISSION_ITEM_REACHED comes on touchdown); the mock used to stop at 11/12.
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission_raw import MissionItem as SdkItem
    from mavsdk.plugins.mission_raw import MissionRaw

    from sitl_mock import free_udp_port

    port = free_udp_port()
    process = subprocess.Popen([sys.executable, "-m", "sitl_mock", "--autopilot", "ardupilot",
                                "--home", ",".join(map(str, HOME)), "--link", f"udpout:127.0.0.1:{port}",
                                "--speedup", "50", "--ready-s", "2"],
                               cwd=REPO_ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = sdk.first_autopilot(10.0)
        assert system is not None
        lat, lon = round(HOME[0] * 1e7), round(HOME[1] * 1e7)
        items = [SdkItem(0, 0, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, lat, lon, HOME[2], 0),
                 SdkItem(1, 3, 22, 0, 1, 0.0, 0.0, 0.0, 0.0, lat, lon, 15.0, 0)]
        items += [SdkItem(i, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, lat + 150 * i, lon + 80 * i, 15.0, 0)
                  for i in range(2, 11)]
        items.append(SdkItem(11, 2, 20, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0, 0))
        mission_raw = MissionRaw(system)
        gcs_deadline = time.monotonic() + 30

        def until_accepted(step, what: str) -> None:
            # As an operator would: a booting ArduCopter refuses an upload (NO_SPACE), arming
            # and GUIDED (no position yet) for its first seconds.
            while True:
                try:
                    step()
                    return
                except Exception as refused:
                    assert time.monotonic() < gcs_deadline, f"the mock never accepted {what}: {refused}"
                    time.sleep(0.2)

        until_accepted(lambda: mission_raw.upload_mission(items), "the upload")
        progress: list[tuple[int, int]] = []
        at_the_end = threading.Event()

        def on_progress(p, _ud) -> None:
            progress.append((p.current, p.total))
            if (p.current, p.total) == (12, 12):
                at_the_end.set()

        mission_raw.subscribe_mission_progress(on_progress)
        action = Action(system)
        until_accepted(action.arm, "arming")
        until_accepted(action.takeoff, "the takeoff")
        mission_raw.start_mission()
        at_the_end.wait(60)
        assert (12, 12) in progress, progress
    finally:
        sdk.destroy()
        process.terminate()
        process.wait(10)


def test_like_sitl_the_mock_can_wait_for_its_ground_station_to_boot():
    """SITL does not boot until a GCS connects to its first TCP port, so a GCS that acts at
    once meets the firmware's first seconds ("Arm: System not initialised")."""
    import socket

    from sitl_mock import MockVehicle

    with MockVehicle(links=["tcpin:127.0.0.1:0"], autopilot="ardupilot", speedup=50.0,
                     boot_on_connect=True) as v:
        assert not v.wait_for(lambda veh: veh.sim_time > 0.0, 0.3)  # nobody connected: no boot
        with socket.create_connection(("127.0.0.1", v.port()), timeout=5):
            assert v.wait_for(lambda veh: veh.sim_time > 1.0, 5.0)
