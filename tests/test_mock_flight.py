"""Flight on the simulated clock: speeds, radii, holds, missions changed in the air, failsafe."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from sitl_mock import MockVehicle, Timing
from sitl_mock.mission_runner import MISSION_STATE_COMPLETE
from sitl_mock.raw_gcs import RawGcs
from uavmon.errors import BadInput
from uavmon.geo.frame import LocalFrame
from uavmon.mission.items import MissionItem

pytestmark = pytest.mark.timeout(40)
ARM, DO_SET_MODE, MISSION_START, RTL = 400, 176, 300, 20


def item_at(v: MockVehicle, seq: int, command: int, east: float, north: float, alt: float,
            p1: float = 0.0, p2: float = 0.0, frame: int = 3) -> MissionItem:
    lat, lon = LocalFrame(v.home[0], v.home[1]).to_latlon(east, north)
    return MissionItem(seq, frame, command, param1=p1, param2=p2, x=round(float(lat) * 1e7),
                       y=round(float(lon) * 1e7), z=alt)


def home_item(v: MockVehicle) -> MissionItem:
    return MissionItem(0, 0, 16, x=round(v.home[0] * 1e7), y=round(v.home[1] * 1e7), z=v.home[2])


def start_mission(v: MockVehicle, gcs: RawGcs) -> None:
    assert v.wait_for(lambda veh: veh.sim_time > veh.prearm_s, 5)
    if v.flavour.name == "px4":
        assert gcs.command(ARM, 1) == 0
        assert gcs.command(DO_SET_MODE, 1, 4, 4) == 0  # AUTO.MISSION
    else:
        assert gcs.command(DO_SET_MODE, 1, 4) == 0  # GUIDED: armable
        assert gcs.command(ARM, 1) == 0
        assert gcs.command(MISSION_START) == 0


def reached_at(v: MockVehicle, seq: int) -> float:
    times = [t for s, t in v.reached_log if s == seq]
    assert times, f"item {seq} never reached: {v.reached_log}"
    return times[0]


def test_px4_cruise_speed_change_speed_radius_and_hold_times() -> None:
    with MockVehicle(autopilot="px4", speedup=200, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        items = [item_at(v, 0, 22, 0, 0, 20.0),
                 item_at(v, 1, 16, 400, 0, 20.0, p1=10.0, p2=5.0),
                 MissionItem(2, 2, 178, param1=1.0, param2=10.0, param3=-1.0),
                 item_at(v, 3, 16, 800, 0, 20.0, p2=5.0)]
        assert gcs.upload(items) == 0
        start_mission(v, gcs)
        assert v.wait_for(lambda veh: any(s == 3 for s, _ in veh.reached_log), 10)
        takeoff = reached_at(v, 0)
        # 400 m at MPC_XY_CRUISE 5 m/s, reached 5 m short (param2), then a 10 s hold
        assert reached_at(v, 1) - takeoff == pytest.approx((400 - 5) / 5 + 10, abs=0.05)
        # after DO_CHANGE_SPEED 10 m/s, from the waypoint it held at
        assert reached_at(v, 3) - reached_at(v, 1) == pytest.approx((400 - 5) / 10, abs=0.05)
        assert v.wait_for(lambda veh: veh.mode == "AUTO.LOITER", 5)  # PX4 loiters after the last item
        gcs.close()


def test_ardupilot_ignores_item_radius_uses_wpnav_radius_and_climbs_at_wpnav_speed_up() -> None:
    with MockVehicle(autopilot="ardupilot", speedup=200, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        items = [home_item(v), item_at(v, 1, 22, 0, 0, 25.0),
                 item_at(v, 2, 16, 0, 300, 25.0, p1=3.0, p2=50.0)]
        assert gcs.upload(items) == 0
        start_mission(v, gcs)
        assert v.wait_for(lambda veh: any(s == 2 for s, _ in veh.reached_log), 10)
        # param2 = 50 m is not stored by ArduCopter: WPNAV_RADIUS 2 m applies
        assert reached_at(v, 2) - reached_at(v, 1) == pytest.approx((300 - 2) / 5 + 3, abs=0.05)
        assert v.mode == "AUTO" and v.wait_for(lambda veh: veh.mission_state == MISSION_STATE_COMPLETE, 2)
        gcs.close()


@pytest.mark.slow
def test_px4_upload_in_flight_restarts_at_the_given_current() -> None:
    with MockVehicle(autopilot="px4", speedup=100, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        first = [item_at(v, 0, 22, 0, 0, 20.0), item_at(v, 1, 16, 2000, 0, 20.0),
                 item_at(v, 2, 16, 4000, 0, 20.0)]
        assert gcs.upload(first) == 0
        start_mission(v, gcs)
        assert v.wait_for(lambda veh: veh.mission_current == 1 and veh.position_enu()[0] > 100, 10)
        second = [item_at(v, 0, 22, 0, 0, 20.0), item_at(v, 1, 16, 0, 3000, 20.0),
                  replace(item_at(v, 2, 16, 0, 600, 30.0), current=1)]
        assert gcs.upload(second) == 0
        assert v.mission_current == 2
        assert v.wait_for(lambda veh: any(s == 2 for s, _ in veh.reached_log), 10)
        # then AUTO.LOITER at the last item itself (it flies the last 10 m of NAV_ACC_RAD)
        assert v.wait_for(lambda veh: veh.position_enu() == pytest.approx((0, 600, 30), abs=0.01), 3)
        assert v.mode == "AUTO.LOITER"
        gcs.close()


@pytest.mark.slow
def test_ardupilot_restarts_its_item_as_uploaded_again_and_takes_appended_items() -> None:
    # SITL (tests/fixtures/sitl/sessions/restart_on_change.json): a write while AUTO flies a waypoint
    # restarts the waypoint at the current index, as the new list has it.
    with MockVehicle(autopilot="ardupilot", speedup=400, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        items = [home_item(v), item_at(v, 1, 22, 0, 0, 20.0), item_at(v, 2, 16, 1000, 0, 20.0),
                 item_at(v, 3, 16, 1000, 1000, 20.0)]
        assert gcs.upload(items) == 0
        start_mission(v, gcs)
        assert v.wait_for(lambda veh: veh.mission_current == 2 and veh.position_enu()[0] > 50, 10)
        changed = [*items[:2], item_at(v, 2, 16, -500, 0, 20.0), item_at(v, 3, 16, 1000, 500, 20.0)]
        assert gcs.upload(changed) == 0
        assert v.mission_current == 2  # item 2 again, now at its new place
        assert v.wait_for(lambda veh: any(s == 2 for s, _ in veh.reached_log), 10)
        assert v.position_enu()[0] < -400  # at item 2 (-500 m), already leaving it
        # while it flies item 3, the GCS appends item 4 with a partial write
        assert v.wait_for(lambda veh: veh.mission_current == 3, 5)
        gcs.mav.mission_write_partial_list_send(1, 1, 4, 4, 0)
        assert gcs.wait("MISSION_REQUEST", where=lambda m: m.seq == 4) is not None
        gcs.send_item(item_at(v, 4, 16, 0, 500, 20.0))
        assert gcs.wait("MISSION_ACK") is not None
        assert v.wait_for(lambda veh: any(s == 4 for s, _ in veh.reached_log), 10)
        seqs = [s for s, _ in v.reached_log]
        assert seqs[-3:] == [2, 3, 4]
        assert v.position_enu()[:2] == pytest.approx((0, 500), abs=3)
        gcs.close()


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.slow
def test_gcs_loss_failsafe_returns_to_launch(flavour: str) -> None:
    timing = Timing(failsafe_floor_s=0.6)
    with MockVehicle(autopilot=flavour, speedup=200, prearm_s=0.5, timing=timing) as v:
        gcs = RawGcs(v.port())
        far = [item_at(v, 1, 22, 0, 0, 20.0), item_at(v, 2, 16, 5000, 0, 20.0)]
        items = [home_item(v), *far] if flavour == "ardupilot" else [replace(i, seq=i.seq - 1) for i in far]
        assert gcs.upload(items) == 0
        start_mission(v, gcs)
        assert v.wait_for(lambda veh: veh.position_enu()[0] > 20, 10)
        gcs.close()  # the radio goes quiet: no more GCS heartbeats
        if flavour == "px4":  # PX4 holds for COM_FAIL_ACT_T before its action
            assert v.wait_for(lambda veh: veh.mode == "AUTO.LOITER", 5)
        assert v.wait_for(lambda veh: veh.mode == v.flavour.rtl_mode, 5)
        assert v.wait_for(lambda veh: not veh.armed, 15)
        e, n, up = v.position_enu()
        assert abs(e) < 0.5 and abs(n) < 0.5 and up == 0.0


@pytest.mark.slow
def test_mission_store_survives_a_restart(tmp_path: Path) -> None:
    store = tmp_path / "vehicle.json"
    with MockVehicle(autopilot="ardupilot", mission_store=str(store)) as v:
        gcs = RawGcs(v.port())
        items = [home_item(v), item_at(v, 1, 22, 0, 0, 20.0), item_at(v, 2, 16, 100, 0, 20.0)]
        assert gcs.upload(items) == 0
        before = v.mission_items()
        gcs.close()
    with MockVehicle(autopilot="ardupilot", mission_store=str(store)) as again:
        assert again.mission_items() == before
        gcs = RawGcs(again.port())
        back = gcs.download()
        assert back is not None and [m.x for m in back] == [i.x for i in items]
        gcs.close()
    with pytest.raises(BadInput, match="written by a ardupilot vehicle"):
        MockVehicle(autopilot="px4", mission_store=str(store))
    store.write_text("{not json")
    with pytest.raises(BadInput, match="not a mission store file"):
        MockVehicle(autopilot="ardupilot", mission_store=str(store))


@pytest.mark.slow
def test_ardupilot_arming_rules_seen_by_a_gcs() -> None:
    with MockVehicle(autopilot="ardupilot", speedup=1, prearm_s=3600) as v:
        gcs = RawGcs(v.port())
        assert gcs.command(ARM, 1) == 4  # FAILED while the pre-arm checks fail
        assert "Arm: Accels inconsistent" in gcs.texts(timeout=0.3)  # ArduCopter SITL's text then
        assert gcs.command(ARM, 1, 21196) == 0 and v.armed  # forced
        gcs.close()
    with MockVehicle(autopilot="ardupilot", speedup=50, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        assert v.wait_for(lambda veh: veh.sim_time > 1, 3)
        assert gcs.upload([home_item(v), item_at(v, 1, 16, 100, 0, 20.0)]) == 0
        assert gcs.command(DO_SET_MODE, 1, 3) == 0  # AUTO while disarmed is fine...
        assert gcs.command(ARM, 1) == 4  # ...but AUTO is not armable
        assert "Arm: AUTO mode not armable" in gcs.texts(timeout=0.3)
        assert gcs.command(DO_SET_MODE, 1, 4) == 0 and gcs.command(ARM, 1) == 0
        assert gcs.command(DO_SET_MODE, 1, 3) == 4  # on the ground, a mission must start with a takeoff
        assert "Auto: Missing Takeoff Cmd" in gcs.texts(timeout=0.3)
        assert gcs.command(RTL) == 0 and v.mode == "RTL"
        gcs.close()
