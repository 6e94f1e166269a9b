"""MAVSDK's own importers (mavsdk v4 native binding, MissionRaw) load the files we write
with the same items. MissionRaw needs a System: a second Mavsdk instance plays the
autopilot over UDP on 127.0.0.1."""

from __future__ import annotations

import dataclasses

import pytest
from mission_samples import sample_mission

from sitl_mock import free_udp_port
from uavmon.mission.items import MissionItem
from uavmon.mission.qgc_plan import write_plan
from uavmon.mission.waypoints import write_waypoints

pytestmark = pytest.mark.timeout(60)


@pytest.fixture(scope="module")
def mission_raw():
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionRaw

    port = free_udp_port()
    autopilot = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    autopilot.add_any_connection(f"udpin://127.0.0.1:{port}")
    ground = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    ground.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = ground.first_autopilot(10.0)
    assert system is not None, "MAVSDK saw no autopilot on loopback"
    plugin = MissionRaw(system)
    yield plugin
    plugin.destroy()
    ground.destroy()
    autopilot.destroy()


def _ours(item) -> MissionItem:
    return MissionItem(seq=item.seq, frame=item.frame, command=item.command, param1=item.param1,
                       param2=item.param2, param3=item.param3, param4=item.param4, x=item.x, y=item.y,
                       z=item.z, current=item.current, autocontinue=item.autocontinue,
                       mission_type=item.mission_type)


MISSIONS = [{}, {"end": "loiter", "speed_mps": None, "altitude_frame": "terrain", "firmware": "px4"}]


@pytest.mark.parametrize("options", MISSIONS, ids=["rtl-relative", "loiter-terrain"])
def test_mavsdk_imports_our_waypoints(tmp_path, mission_raw, options):
    mission = sample_mission(**options)
    path = tmp_path / "tour.waypoints"
    write_waypoints(path, mission)
    imported = [_ours(i) for i in mission_raw.import_mission_planner_mission(str(path)).mission_items]
    home, items = imported[0], imported[1:]
    assert (home.seq, home.command, home.frame, home.x, home.y) == (0, 16, 0, mission.home.x, mission.home.y)
    assert items == [item.renumbered(item.seq + 1) for item in mission.items]


@pytest.mark.parametrize("options", MISSIONS, ids=["rtl-relative", "loiter-terrain"])
def test_mavsdk_imports_our_plan(tmp_path, mission_raw, options):
    mission = sample_mission(**options)
    path = tmp_path / "tour.plan"
    write_plan(path, mission)
    data = mission_raw.import_qgroundcontrol_mission(str(path))
    items = [_ours(i) for i in data.mission_items]
    # A .plan has no "current" flag; MAVSDK marks the first item current, as a vehicle would.
    assert items[0].current == 1
    assert [dataclasses.replace(i, current=0) for i in items] == list(mission.items)
    fence = [_ours(i) for i in data.geofence_items]
    assert [(f.x, f.y) for f in fence] == list(mission.fence)
    assert {(f.command, f.param1) for f in fence} == {(5001, float(len(mission.fence)))}
