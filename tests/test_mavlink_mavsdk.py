"""uavmon's ground station against a third-party vehicle: MAVSDK's MissionRawServer over UDP.

What the server reports as received must be exactly what we sent (every wire field), and
what we read back must equal what we uploaded.
"""

from __future__ import annotations

import math

import pytest
from mavsdk.plugins.mission_raw_server import MissionRawServerResult

from sitl_mock import free_udp_port
from sitl_mock.mavsdk_autopilot import MavsdkAutopilot, as_tuple
from uavmon.mavlink import MissionTransferFailed, ModeUnavailable, Vehicle
from uavmon.mavlink.flavour import FlightMode
from uavmon.mission.items import (
    CMD_DO_CHANGE_SPEED,
    CMD_NAV_RALLY_POINT,
    CMD_NAV_RETURN_TO_LAUNCH,
    CMD_NAV_TAKEOFF,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL_RELATIVE_ALT_INT,
    FRAME_MISSION,
    MissionItem,
    MissionType,
    encode_deg,
)

pytestmark = pytest.mark.timeout(60)


def survey(n_waypoints: int = 17, lat0: float = 0.0123456, lon0: float = 37.0712345) -> list[MissionItem]:
    """A realistic mission: takeoff, speed, waypoints with hold/radius, RTL (exact float32s)."""
    items = [MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_TAKEOFF, z=100.0),
             MissionItem(1, FRAME_MISSION, CMD_DO_CHANGE_SPEED, param1=1.0, param2=20.0,
                         param3=-1.0)]
    for i in range(n_waypoints):
        items.append(MissionItem(len(items), FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_WAYPOINT,
                                 param1=30.0, param2=10.0, x=encode_deg(lat0 + 0.01 * (i % 5)),
                                 y=encode_deg(lon0 + 0.0137 * (i // 5)), z=100.0))
    items.append(MissionItem(len(items), FRAME_MISSION, CMD_NAV_RETURN_TO_LAUNCH))
    return items


@pytest.fixture(scope="module")
def rig():
    port = free_udp_port()
    autopilot = MavsdkAutopilot(port)
    vehicle = Vehicle.connect(f"udpin:127.0.0.1:{port}", timeout_s=10)
    yield autopilot, vehicle
    vehicle.close()
    autopilot.close()


@pytest.fixture
def autopilot(rig):
    rig[0].reset()
    return rig[0]


@pytest.fixture
def vehicle(rig):
    return rig[1]


def test_detects_a_generic_autopilot(vehicle):
    assert vehicle.identity.sysid == 1 and vehicle.identity.compid == 1
    assert vehicle.flavour.name == "generic"  # MAVSDK reports MAV_AUTOPILOT_GENERIC
    with pytest.raises(ModeUnavailable, match="no known number for mode RTL"):
        vehicle.set_mode(FlightMode.RTL)


def test_upload_is_accepted_and_received_exactly(autopilot, vehicle):
    items = survey()
    assert len(items) == 20
    progress = []
    vehicle.upload_mission(items, progress=lambda done, total: progress.append((done, total)))
    [(result, received)] = autopilot.incoming(1)
    assert result == MissionRawServerResult.SUCCESS
    assert [as_tuple(item) for item in received] == [as_tuple(item) for item in items]
    assert progress[-1] == (20, 20)


def test_upload_with_verify_reads_back_the_same_items(autopilot, vehicle):
    items = survey(5)
    vehicle.upload_mission(items, verify=True)
    back = vehicle.download_mission()
    assert back.home is None  # no home item outside ArduPilot
    assert [as_tuple(item) for item in back.items] == [as_tuple(item) for item in items]


def test_append_reuploads_the_whole_mission_when_there_are_no_partial_writes(autopilot, vehicle):
    first = survey(3)
    vehicle.upload_mission(first)
    extra = survey(2)[2:4]
    on_board = vehicle.append_mission(extra)
    assert len(on_board) == len(first) + 2
    missions = autopilot.incoming(2)
    assert len(missions) == 2
    _, received = missions[1]
    assert [(i.command, i.x, i.y) for i in received] == \
        [(i.command, i.x, i.y) for i in [*first, *extra]]
    assert [i.seq for i in received] == list(range(len(first) + 2))


def test_clear_empties_the_mission(autopilot, vehicle):
    vehicle.upload_mission(survey(2))
    vehicle.clear_mission()
    assert autopilot.wait_clears(1) == 1
    assert vehicle.download_mission().items == []


def test_rally_points_go_as_their_own_mission_type(autopilot, vehicle):
    # (No empty upload here: MAVSDK 4.1's MissionRawServer aborts the process on the next
    # upload after a MISSION_COUNT of 0; the mock covers empty uploads.)
    rally = [MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_RALLY_POINT,
                         x=encode_deg(0.02), y=encode_deg(37.08), z=50.0)]
    vehicle.upload_mission(rally, mission_type=MissionType.RALLY)
    [(result, received)] = autopilot.incoming(1)
    assert result == MissionRawServerResult.SUCCESS
    assert [as_tuple(i) for i in received] == \
        [as_tuple(MissionItem(**{**rally[0].__dict__, "mission_type": MissionType.RALLY}))]


def test_nan_params_survive_the_round_trip(autopilot, vehicle):
    items = [MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT_INT, CMD_NAV_WAYPOINT, param4=math.nan,
                         x=encode_deg(0.01), y=encode_deg(37.1), z=80.0)]
    vehicle.upload_mission(items, verify=True)
    assert math.isnan(vehicle.download_mission().items[0].param4)


def test_verify_reports_the_first_differing_item(autopilot, vehicle):
    vehicle.upload_mission(survey(3))
    with pytest.raises(MissionTransferFailed, match=r"read-back differs at item 2: y: sent"):
        wrong = survey(3)
        wrong[2] = MissionItem(**{**wrong[2].__dict__, "y": wrong[2].y + 1})
        vehicle.missions.verify(wrong)
