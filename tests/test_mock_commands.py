"""Commands a GCS sends outside a mission: takeoff, land, RTL, modes, current item, reposition."""

from __future__ import annotations

import math

import pytest

from sitl_mock import MockVehicle
from sitl_mock.flavour import PX4_MODES
from sitl_mock.raw_gcs import RawGcs, waypoints

pytestmark = pytest.mark.timeout(30)
TAKEOFF, LAND, RTL, DO_SET_MODE, REPOSITION, SET_CURRENT, ARM = 22, 21, 20, 176, 192, 224, 400


def test_ardupilot_guided_takeoff_reposition_and_land() -> None:
    with MockVehicle(autopilot="ardupilot", speedup=100, prearm_s=0.2) as v:
        gcs = RawGcs(v.port())
        v.wait_for(lambda veh: veh.sim_time > 0.5, 3)
        assert gcs.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == 4  # not armed: FAILED
        assert gcs.command(DO_SET_MODE, 1, 4) == 0 and gcs.command(ARM, 1) == 0
        assert gcs.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == 0
        assert v.wait_for(lambda veh: veh.position_enu()[2] == pytest.approx(10, abs=0.01), 5)
        lat, lon = v.home[0] + 0.001, v.home[1]
        assert gcs.command(REPOSITION, -1, 1, 0, math.nan, lat, lon, v.home[2] + 15) == 0
        # COMMAND_LONG carries degrees as float32: ~4e-6 deg at this longitude
        assert v.wait_for(lambda veh: veh.position() == pytest.approx((lat, lon, 15.0), abs=5e-6), 8)
        assert gcs.command(LAND) == 0 and v.mode == "LAND"
        assert v.wait_for(lambda veh: veh.landed and not veh.armed, 10)
        gcs.close()


@pytest.mark.slow
def test_px4_takeoff_to_mis_takeoff_alt_then_rtl() -> None:
    with MockVehicle(autopilot="px4", speedup=100, prearm_s=0.2) as v:
        gcs = RawGcs(v.port())
        v.wait_for(lambda veh: veh.sim_time > 0.5, 3)
        assert gcs.command(ARM, 1) == 0
        assert gcs.command(TAKEOFF, -1, 0, 0, math.nan, math.nan, math.nan, math.nan) == 0
        assert v.mode == "AUTO.TAKEOFF"
        assert v.wait_for(lambda veh: veh.mode == "AUTO.LOITER", 5)
        assert v.position_enu()[2] == pytest.approx(2.5, abs=0.01)  # MIS_TAKEOFF_ALT
        assert gcs.command(RTL) == 0 and v.mode == "AUTO.RTL"
        assert v.wait_for(lambda veh: not veh.armed, 15)
        assert v.position_enu() == pytest.approx((0, 0, 0), abs=0.01)
        gcs.close()


def test_set_mode_message_and_unknown_modes() -> None:
    with MockVehicle(autopilot="px4", speedup=20) as v:
        gcs = RawGcs(v.port())
        gcs.mav.set_mode_send(1, 1, PX4_MODES["POSCTL"])
        assert v.wait_for(lambda veh: veh.mode == "POSCTL", 2)
        hb = gcs.wait("HEARTBEAT", where=lambda m: m.custom_mode == PX4_MODES["POSCTL"])
        assert hb is not None
        assert gcs.command(DO_SET_MODE, 1, 9, 9) == 3  # no such PX4 mode: UNSUPPORTED
        assert gcs.command(DO_SET_MODE, 1, 4, 4) == 1  # AUTO.MISSION with no mission: rejected
        gcs.close()
    with MockVehicle(autopilot="ardupilot", speedup=20) as v:
        gcs = RawGcs(v.port())
        assert gcs.command(DO_SET_MODE, 1, 99) == 4  # no such copter mode: FAILED
        gcs.close()


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_set_mission_current_before_the_flight(flavour: str) -> None:
    with MockVehicle(autopilot=flavour, speedup=20) as v:
        gcs = RawGcs(v.port())
        assert gcs.upload(waypoints(v.home, 5, with_home=flavour == "ardupilot")) == 0
        gcs.mav.request_data_stream_send(1, 1, 2, 4, 1)  # ArduPilot: EXTENDED_STATUS carries it
        assert gcs.command(SET_CURRENT, 3) == 0
        current = gcs.wait("MISSION_CURRENT", where=lambda m: m.seq == 3)
        assert current is not None and v.mission_current == 3
        assert gcs.command(SET_CURRENT, 40) in (2, 4)  # out of range: refused
        gcs.mav.mission_set_current_send(1, 1, 2)  # the legacy message does the same
        assert v.wait_for(lambda veh: veh.mission_current == 2, 2)
        gcs.close()
