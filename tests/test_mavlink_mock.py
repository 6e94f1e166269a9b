"""The ground-station layer flying the mock vehicle, both flavours, over real UDP: the same
calls and the same item numbering whatever the autopilot (ArduPilot's home stays hidden)."""

from __future__ import annotations

import time
from dataclasses import replace

import pytest

from sitl_mock import MockVehicle
from sitl_mock.raw_gcs import RawGcs
from uavmon.mavlink import CommandRejected, FlightMode, Vehicle
from uavmon.mavlink.mission_transfers import list_difference
from uavmon.mavlink.telemetry import REFUSAL_LEAD_S
from uavmon.mavlink.wire import mavutil
from uavmon.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    FRAME_MISSION,
    MissionItem,
    encode_deg,
)

pytestmark = pytest.mark.timeout(60)
FLAVOURS = ["ardupilot", "px4"]


def survey(home, n: int, *, step_deg: float = 0.0002, rtl: bool = True) -> list[MissionItem]:
    lat, lon, _ = home
    items = [MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_TAKEOFF, z=20.0),
             MissionItem(1, FRAME_MISSION, CMD_DO_CHANGE_SPEED, param1=1.0, param2=8.0, param3=-1.0)]
    for i in range(n):
        items.append(MissionItem(len(items), FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_WAYPOINT,
                                 param1=2.0, param2=3.0, x=encode_deg(lat + step_deg * (i + 1)),
                                 y=encode_deg(lon + step_deg * (i % 2)), z=20.0))
    if rtl:
        items.append(MissionItem(len(items), FRAME_MISSION, CMD_NAV_RETURN_TO_LAUNCH))
    return items


@pytest.fixture
def fly():
    opened = []

    def make(flavour: str, *, speedup: float = 50.0, prearm_s: float = 0.5, tlog=None):
        mock = MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=flavour, speedup=speedup,
                           prearm_s=prearm_s).start()
        opened.append(mock)
        vehicle = Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}", timeout_s=10, tlog=tlog)
        opened.append(vehicle)
        return mock, vehicle

    yield make
    for thing in reversed(opened):
        (thing.close if isinstance(thing, Vehicle) else thing.stop)()


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_round_trip_clear_and_set_current(fly, flavour):
    mock, vehicle = fly(flavour)
    assert vehicle.flavour.name == {"ardupilot": "ArduPilot", "px4": "PX4"}[flavour]
    items = survey(mock.home, 8)
    vehicle.upload_mission(items, verify=True)
    on_board = mock.mission_items()
    assert len(on_board) == len(items) + (1 if flavour == "ardupilot" else 0)  # home at seq 0
    back = vehicle.download_mission()
    assert [i.seq for i in back.items] == list(range(len(items)))
    assert list_difference(items, back.items, vehicle.flavour) is None
    assert [(i.command, i.x, i.y) for i in back.items] == [(i.command, i.x, i.y) for i in items]
    if flavour == "ardupilot":
        assert back.home is not None and abs(back.home.lat_deg - mock.home[0]) < 1e-6
    else:
        assert back.home is None
    vehicle.set_current(4)
    vehicle.wait_current(4, timeout_s=10)
    assert mock.mission_current == 4 + (1 if flavour == "ardupilot" else 0)
    vehicle.clear_mission()
    assert vehicle.download_mission().items == []


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_append_while_flying_carries_on(fly, flavour, tmp_path):
    tlog = tmp_path / "append.tlog"
    mock, vehicle = fly(flavour, tlog=str(tlog))
    items = survey(mock.home, 3, rtl=False)
    vehicle.upload_mission(items)
    vehicle.start_mission()
    vehicle.wait_reached(2, timeout_s=120)  # the first waypoint
    extra = survey(mock.home, 6, rtl=False)[5:8]  # three more waypoints further on
    on_board = vehicle.append_mission(extra)
    assert len(on_board) == len(items) + 3
    assert len(mock.mission_items()) == len(on_board) + (1 if flavour == "ardupilot" else 0)
    vehicle.wait_reached(len(on_board) - 1, timeout_s=300)
    reached = [r.seq for r in vehicle.snapshot().reached]
    assert reached == sorted(reached) and reached[-1] == len(on_board) - 1  # never restarted
    vehicle.close()
    log = mavutil.mavlink_connection(str(tlog))
    sent = set()
    while (msg := log.recv_match(type=["MISSION_WRITE_PARTIAL_LIST", "MISSION_COUNT"])) is not None:
        if msg.get_srcSystem() == 255:
            sent.add(msg.get_type())
    # ArduPilot appends with partial writes; PX4 has none and gets the whole mission again.
    assert sent == ({"MISSION_COUNT", "MISSION_WRITE_PARTIAL_LIST"} if flavour == "ardupilot"
                    else {"MISSION_COUNT"})
    if flavour == "ardupilot":
        assert len(on_board) == len(items) + 3


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_arm_waits_until_the_vehicle_is_ready(fly, flavour):
    mock, vehicle = fly(flavour, speedup=20.0, prearm_s=8.0)
    vehicle.arm(timeout_s=60)
    assert vehicle.telemetry.armed and mock.armed
    assert mock.sim_time >= 8.0  # it waited for the pre-arm checks rather than failing


def test_arm_refusal_is_retried_and_reported_with_the_vehicles_reason(fly):
    mock, vehicle = fly("ardupilot", speedup=20.0)
    vehicle.upload_mission(survey(mock.home, 2))
    vehicle.set_mode(FlightMode.MISSION)  # AUTO is not an armable mode on ArduCopter
    with pytest.raises(CommandRejected) as err:
        vehicle.arm(timeout_s=3)
    assert err.value.attempts >= 2 and "AUTO mode not armable" in str(err.value)
    assert not mock.armed


def test_a_refusal_is_explained_only_by_the_text_sent_beside_it(fly):
    """A text heard earlier in the exchange is not a refusal's reason: when the vehicle's own
    explanation is lost, no reason beats a misleading one."""
    mock, vehicle = fly("ardupilot", speedup=20.0)
    telemetry = vehicle.telemetry
    mock.statustext("EKF3 IMU0 is using GPS")
    telemetry.wait_until(lambda _: any(t.text == "EKF3 IMU0 is using GPS" for t in telemetry.statustexts),
                         5.0, "the first text")
    time.sleep(REFUSAL_LEAD_S + 0.2)
    assert telemetry.reason_for_refusal(0.1) is None
    mock.statustext("Only 650 items are supported", mavutil.mavlink.MAV_SEVERITY_WARNING)
    assert telemetry.reason_for_refusal(2.0) == "Only 650 items are supported"


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_takeoff_modes_and_mission_progress(fly, flavour):
    mock, vehicle = fly(flavour)
    vehicle.takeoff(12.0)
    assert vehicle.telemetry.position.rel_alt_m >= 11.4 and mock.position()[2] >= 11.4
    for mode in (FlightMode.HOLD, FlightMode.GUIDED):
        vehicle.set_mode(mode)
    assert vehicle.telemetry.mode in (FlightMode.HOLD, FlightMode.GUIDED)
    target = (mock.home[0] + 0.0003, mock.home[1] - 0.0002)
    # COMMAND_INT DO_REPOSITION. (The mock's PX4 stops at its 10 m acceptance radius rather
    # than converging on the point, hence the radius here.)
    vehicle.goto(*target, 15.0, wait=True, radius_m=11.0, timeout_s=120)
    lat, lon, up = mock.position()
    assert abs(lat - target[0]) < 1e-4 and abs(lon - target[1]) < 1e-4 and abs(up - 15.0) < 1.0
    items = survey(mock.home, 4)
    vehicle.upload_mission(items)
    vehicle.start_mission(from_seq=2)
    assert vehicle.telemetry.mode is FlightMode.MISSION
    last_waypoint = len(items) - 2
    vehicle.wait_reached(last_waypoint, timeout_s=120)
    seqs = [r.seq for r in vehicle.snapshot().reached]
    assert seqs == list(range(2, last_waypoint + 1))
    assert vehicle.telemetry.mission_total == len(items)
    vehicle.return_to_launch()
    assert vehicle.telemetry.mode is FlightMode.RTL
    vehicle.land()
    assert vehicle.telemetry.mode is FlightMode.LAND


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_fence_upload_then_an_item_outside_it_is_refused_and_named(fly, flavour):
    from uavmon.mavlink import MissionTransferFailed
    from uavmon.mission.items import MissionType
    from uavmon.mission.mission import Mission

    mock, vehicle = fly(flavour)
    lat, lon, _ = mock.home
    square = tuple((encode_deg(lat + dy), encode_deg(lon + dx))
                   for dy, dx in ((-0.01, -0.01), (-0.01, 0.01), (0.01, 0.01), (0.01, -0.01)))
    fence = Mission(items=(), fence=square).fence_items()
    vehicle.upload_mission(fence, MissionType.FENCE, verify=True)
    assert len(mock.mission_items(MissionType.FENCE)) == 4  # no home item in a fence list
    inside = survey(mock.home, 3)
    vehicle.upload_mission(inside)
    outside = [*inside[:3], MissionItem(3, FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_WAYPOINT,
                                        x=encode_deg(lat + 0.05), y=encode_deg(lon), z=20.0)]
    with pytest.raises(MissionTransferFailed) as err:
        vehicle.upload_mission(outside)
    failure = err.value
    assert failure.seq == 3 and failure.result is not None and failure.result.startswith("MAV_MISSION_")
    assert "the vehicle said:" in str(failure) and "fence" in str(failure).lower()
    assert list_difference(inside, vehicle.download_mission().items, vehicle.flavour) is None


@pytest.mark.slow
def test_an_append_waits_out_a_transfer_another_station_left_open(fly):
    """ArduPilot DENIES a partial write while it receives a list (another station's, or ours
    whose first request was lost, while our quicker resend of the opener arrives): the append
    waits for the vehicle to drop it (8 s of its clock) instead of failing at once."""
    mock, vehicle = fly("ardupilot")
    items = survey(mock.home, 2, rtl=False)
    vehicle.upload_mission(items)
    other = RawGcs(mock.port(), sysid=254, wait_booted=False)
    try:
        other.mav.mission_count_send(1, 1, 5, 0)  # opens an upload and never sends an item
        assert other.wait(("MISSION_REQUEST_INT", "MISSION_REQUEST"), timeout=3.0) is not None
        extra = replace(items[-1], param1=5.0)
        on_board = vehicle.append_mission([extra])
    finally:
        other.close()
    assert len(on_board) == len(items) + 1
    assert list_difference([*items, extra], vehicle.download_mission().items, vehicle.flavour) is None
