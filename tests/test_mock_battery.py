"""The mock's battery over real loopback MAVLink: it drains by the pack's draw and is reported
in SYS_STATUS and BATTERY_STATUS, its low-battery failsafe returns the vehicle when the ground
station does nothing, and MAV_CMD_BATTERY_RESET (ArduPilot's swap) is acknowledged and refills."""

from __future__ import annotations

import struct

import pytest

from sitl_mock import MockVehicle
from sitl_mock.battery import PACK_V, Battery, Pack, battery_params, parse_pack
from sitl_mock.flavour import FLAVOURS
from sitl_mock.kinematics import fly, hold
from sitl_mock.params import ParamTable
from sitl_mock.raw_gcs import RawGcs
from uavmon.errors import BadInput

pytestmark = pytest.mark.timeout(30)
TAKEOFF, DO_SET_MODE, ARM, BATTERY_RESET = 22, 176, 400, 42651
EXTENDED_STATUS, EXTRA3 = 2, 12
QUAD = Pack(200.0, 400.0, 444.0)


def battery(pack: Pack = QUAD) -> Battery:
    return Battery("ardupilot", pack, ParamTable(FLAVOURS["ardupilot"], 1, battery_params("ardupilot", pack)))


def test_the_pack_drains_at_cruise_along_a_leg_at_hold_hovering_and_not_on_the_ground() -> None:
    b = battery()
    b.advance(hold(0.0, (0.0, 0.0, 0.0)), 100.0)  # on the ground
    assert b.used_wh == 0.0
    b.on_leg(fly(100.0, (0, 0, 0), (0, 0, 100), 5, 2.5, 0.5), 140.0)  # 40 s climb
    b.on_leg(fly(140.0, (0, 0, 100), (900, 0, 100), 15, 2.5, 0.5), 200.0)  # 60 s leg
    b.advance(fly(140.0, (0, 0, 100), (900, 0, 100), 15, 2.5, 0.5), 290.0)  # 90 s hovering at its end
    assert b.used_wh == pytest.approx((40 * 444 + 60 * 400 + 90 * 444) / 3600)
    assert b.consumed_mah == pytest.approx(1000 * b.used_wh / PACK_V)
    assert b.remaining_pct == int(100 * (1 - b.used_wh / 200.0))


def test_bad_battery_options_are_one_line() -> None:
    assert parse_pack("200,400,444") == QUAD
    for text in ("200,400", "200,-1,444", "a,b,c", "200,400,inf"):
        with pytest.raises(BadInput, match="--battery"):
            parse_pack(text)


def fly_up(v: MockVehicle, gcs: RawGcs, alt: float = 50.0) -> None:
    assert gcs.command(DO_SET_MODE, 1, 4) == 0 and gcs.command(ARM, 1) == 0  # GUIDED, armed
    assert gcs.command(TAKEOFF, 0, 0, 0, 0, 0, 0, alt) == 0
    assert v.wait_for(lambda veh: veh.position_enu()[2] == pytest.approx(alt, abs=0.01), 10)


def test_sys_status_and_battery_status_report_the_drain_and_a_reset_refills() -> None:
    with MockVehicle(autopilot="ardupilot", speedup=200, prearm_s=0.2, battery=QUAD) as v:
        gcs = RawGcs(v.port())
        gcs.mav.request_data_stream_send(1, 1, EXTENDED_STATUS, 2, 1)
        gcs.mav.request_data_stream_send(1, 1, EXTRA3, 2, 1)
        full = gcs.wait("BATTERY_STATUS")
        assert full.battery_remaining == 100 and full.current_consumed == 0
        fly_up(v, gcs)
        # a 200 Wh pack hovering at 444 W: 1 % every 16.2 s
        low = gcs.wait("SYS_STATUS", 10, where=lambda m: m.battery_remaining <= 90)
        assert low is not None and low.current_battery == round(100 * 444 / PACK_V)
        status = gcs.wait("BATTERY_STATUS", 5, where=lambda m: m.battery_remaining <= 90)
        assert status is not None
        used_wh = status.energy_consumed / 36.0
        # energy_consumed comes in whole hectojoules: the percentage is that of a drain within
        # half a hectojoule of it (at a boundary either side's)
        shares = {int(100 * (1 - (used_wh + d / 36.0) / 200.0) + 1e-6) for d in (-0.5, 0.5)}
        assert status.battery_remaining in shares, (status.battery_remaining, used_wh)
        assert status.current_consumed == pytest.approx(1000 * used_wh / PACK_V, abs=1)
        assert gcs.command(BATTERY_RESET, 1, 100) == 0  # ACCEPTED
        refilled = gcs.wait("BATTERY_STATUS", 5, where=lambda m: m.battery_remaining >= 99)  # still hovering
        assert refilled is not None and refilled.current_consumed < status.current_consumed
        gcs.close()


@pytest.mark.parametrize("action, mode", [(2, "RTL"), (1, "LAND")])
def test_the_low_battery_failsafe_acts_at_its_threshold_when_the_gcs_does_nothing(action, mode) -> None:
    with MockVehicle(autopilot="ardupilot", speedup=400, prearm_s=0.2, battery=QUAD) as v:
        gcs = RawGcs(v.port())
        capacity = v.params["BATT_CAPACITY"]
        assert v.params["BATT_FS_LOW_ACT"] == 0  # the firmware's default: nothing happens
        for name, value in (("BATT_LOW_MAH", round(0.8 * capacity)), ("BATT_FS_LOW_ACT", action)):
            gcs.mav.param_set_send(1, 1, name.encode(), value, 6)
            assert gcs.wait("PARAM_VALUE", where=lambda m, n=name: m.param_id == n).param_value == value
        fly_up(v, gcs)
        assert v.wait_for(lambda veh: veh.mode == mode, 15)
        left_mah = capacity - v.battery.consumed_mah
        assert 0.79 * capacity <= left_mah < round(0.8 * capacity)  # at the threshold, not before
        assert any(t.startswith("Battery 1 is low 25.20V used") for t in gcs.texts())
        assert v.wait_for(lambda veh: veh.landed and not veh.armed, 15)
        gcs.close()


def test_px4_returns_at_its_critical_level_with_com_low_bat_act_3() -> None:
    with MockVehicle(autopilot="px4", speedup=400, prearm_s=0.2, battery=QUAD) as v:
        gcs = RawGcs(v.port())
        return_at_critical = struct.unpack("<f", struct.pack("<i", 3))[0]  # PX4 sends integers bytewise
        for name, value, kind in (("BAT_CRIT_THR", 0.9, 9), ("BAT_LOW_THR", 0.95, 9),
                                  ("COM_LOW_BAT_ACT", return_at_critical, 6)):
            gcs.mav.param_set_send(1, 1, name.encode(), value, kind)
            assert gcs.wait("PARAM_VALUE", where=lambda m, n=name: m.param_id == n) is not None
        assert v.params["COM_LOW_BAT_ACT"] == 3
        assert gcs.command(ARM, 1) == 0
        assert gcs.command(TAKEOFF, -1, 0, 0, float("nan"), float("nan"), float("nan"), v.home[2] + 40) == 0
        assert v.wait_for(lambda veh: veh.mode == "AUTO.RTL", 15)
        assert v.battery.remaining_fraction < 0.9
        gcs.close()
