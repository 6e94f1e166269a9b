"""The ArduPlane flavour of the mock: its modes, a fixed wing's paths, loiters, RTL and landing.

The paths are checked on the airframe alone (closed form, no clock), the firmware's answers and
a whole flight on the real mock over UDP at a high speedup.
"""

from __future__ import annotations

import math
import time
from itertools import pairwise

import pytest

from sitl_mock import MockVehicle
from sitl_mock.fixed_wing import FixedWingFlight, Wing
from sitl_mock.flight import Performance
from sitl_mock.kinematics import Vec3
from sitl_mock.raw_gcs import RawGcs
from uavmon.fly.items import FlightItems
from uavmon.geo.frame import LocalFrame
from uavmon.geo.network import NetworkArea
from uavmon.mavlink.flavour import eas2tas_squared, flavour_for
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem
from uavmon.model.grid import Grid

pytestmark = pytest.mark.timeout(60)
ARM, DO_SET_MODE, MISSION_START, DO_SET_MISSION_CURRENT = 400, 176, 300, 224
PLANE_MODES = {"MANUAL": 0, "AUTO": 10, "RTL": 11, "LOITER": 12, "TAKEOFF": 13, "GUIDED": 15}
LOITER_RADIUS = 60.0  # WP_LOITER_RAD


def flown(radius: float, amsl_m: float) -> float:
    """The circle ArduPlane flies for a loiter `radius` at `amsl_m`: widened by EAS2TAS squared
    (the ground station's standard-atmosphere form; the mock computes it from pressure)."""
    return radius * eas2tas_squared(amsl_m)


def as_flown(radius: float, amsl_m: float) -> object:
    """`radius` as flown at `amsl_m`, within the two atmosphere forms' 0.1 % of each other."""
    return pytest.approx(flown(radius, amsl_m), rel=2e-3)


def flight(cruise: float = 12.0) -> FixedWingFlight:
    """An airframe that turns as its L1 loiter asks: it settles on the circle it is given."""
    return FixedWingFlight(Performance(cruise, 5.0, 5.0), Wing(turn_share=1.0))


def samples(f: FixedWingFlight, t0: float, t1: float, step: float = 0.5) -> list[Vec3]:
    out = []
    t = t0
    while t <= t1:
        f.advance(t)
        out.append(f.position(t))
        t += step
    return out


def test_takeoff_climbs_forward_along_the_course_and_then_circles() -> None:
    f = flight()
    done: list[float] = []
    f.takeoff(0.0, 50.0, done.append)
    f.advance(100.0)
    assert done == [pytest.approx(10.0)]  # 50 m at TECS_CLMB_MAX 5 m/s
    e, n, up = f.position(10.0)
    assert up == pytest.approx(50.0) and e == pytest.approx(0.0)
    assert n == pytest.approx(120.0)  # 10 s at 12 m/s on its course (north)
    speeds = [math.hypot(*f.velocity(t)[:2]) for t in (5.0, 30.0, 90.0)]
    assert speeds == pytest.approx([12.0] * 3)  # never a hover


def test_turns_are_limited_by_the_roll_limit_and_legs_are_flown_at_cruise() -> None:
    f = flight()
    f.takeoff(0.0, 30.0, lambda t: None)
    f.advance(6.0)
    f.goto(6.0, (0.0, -500.0, 30.0), 90.0, 0.0, lambda t: None)  # behind it: a U-turn first
    max_rate = 9.80665 * math.tan(math.radians(45)) / 12.0  # rad/s of a coordinated turn
    track = samples(f, 6.0, 60.0, 0.1)
    courses = [math.atan2(b[0] - a[0], b[1] - a[1]) for a, b in pairwise(track)]
    turn_rates = [abs(math.remainder(c2 - c1, 2 * math.pi)) / 0.1 for c1, c2 in pairwise(courses)]
    assert max(turn_rates) <= max_rate * 1.05
    assert max(turn_rates) >= max_rate * 0.9  # it does turn as hard as it may
    steps = [math.dist(a[:2], b[:2]) / 0.1 for a, b in pairwise(track)]
    assert min(steps) == pytest.approx(12.0, rel=0.02) and max(steps) == pytest.approx(12.0, rel=0.02)


def test_a_loiter_is_a_circle_of_the_loiter_radius_round_its_point_for_its_time() -> None:
    f = flight(16.0)
    f.takeoff(0.0, 40.0, lambda t: None)
    f.advance(8.0)
    done: list[float] = []
    centre = (400.0, 300.0, 40.0)
    f.loiter(8.0, centre, 2.0, 120.0, done.append)
    f.advance(1000.0)
    assert len(done) == 1
    on_circle = done[0] - 120.0
    track = samples(f, on_circle, done[0], 0.25)
    radii = [math.dist(p[:2], centre[:2]) for p in track]
    assert min(radii) == as_flown(LOITER_RADIUS, 40.0) and max(radii) == as_flown(LOITER_RADIUS, 40.0)
    assert max(radii) - min(radii) < 0.01
    turned = 120.0 * 16.0 / LOITER_RADIUS  # radians round the circle in the hold
    assert turned > 2 * math.pi  # more than one full turn: it circles, it does not hover
    assert all(p[2] == pytest.approx(40.0) for p in track)


def test_loiter_turns_take_as_long_as_their_turns_and_minimum_airspeed_holds() -> None:
    f = flight(5.0)  # asked for less than AIRSPEED_MIN: it flies at 9 m/s
    assert f.airspeed() == 9.0
    done: list[float] = []
    f.takeoff(0.0, 20.0, lambda t: None)
    f.advance(4.0)
    f.loiter_turns(4.0, (0.0, 300.0, 20.0), 2.0, 3.0, 80.0, False, done.append)
    on_circle = f.leg.t1
    f.advance(1e6)
    assert done[0] - on_circle == pytest.approx(3 * 2 * math.pi * flown(80.0, 20.0) / 9.0, rel=2e-3)


def test_a_loiter_circle_widens_with_the_fields_height_as_arduplanes_does() -> None:
    """AP_L1_Control::loiter_radius: WP_LOITER_RAD times EAS2TAS squared. SITL's plane.parm
    (WP_LOITER_RAD 80) at a 1800-m field flies a 100-m-up loiter ~107 m out: 96 m nominal."""
    wing = Wing(loiter_radius_m=80.0, home_amsl_m=1800.0)
    assert wing.flown_radius(80.0, 100.0) == pytest.approx(96.4, abs=0.5)
    assert wing.flown_radius(80.0, 100.0) == pytest.approx(flown(80.0, 1900.0), rel=2e-3)
    assert Wing().flown_radius(80.0, 0.0) == pytest.approx(80.0, rel=1e-3)  # sea level: as set


def test_a_loiter_settles_outside_its_circle_as_arduplane_sitls_plane_does() -> None:
    """Measured on ArduPlane SITL (plane model, plane.parm, NAVL1_PERIOD 15), a 1800-m field,
    100 m up: WP_LOITER_RAD 33, 25 and 21 at 15.2 m/s airspeed flew circles of 50.5, 42.7 and
    39.0 m once settled, and 33 and 21 at 17.5 m/s 53.3 and 42.9 m; plane.parm's own 80 at its
    22 m/s cruise ~107 m. An airframe that turns as asked flies the circle it is given."""
    wing = Wing(home_amsl_m=1800.0)
    for setting, airspeed, circle in ((33, 15.2, 50.5), (25, 15.2, 42.7), (21, 15.2, 39.0),
                                      (33, 17.5, 53.3), (21, 17.5, 42.9)):
        settled = wing.settled_radius(setting, 100.0, wing.true_speed(airspeed))
        assert settled == pytest.approx(circle, abs=0.8)
    assert wing.settled_radius(80.0, 100.0, wing.true_speed(22.0)) == pytest.approx(107.0, abs=1.5)
    assert Wing(turn_share=1.0, home_amsl_m=1800.0).settled_radius(33.0, 100.0, 20.0) == \
        pytest.approx(wing.flown_radius(33.0, 100.0))


def test_rtl_ends_circling_over_home_at_the_return_altitude() -> None:
    f = flight()
    f.takeoff(0.0, 30.0, lambda t: None)
    f.advance(6.0)
    f.goto(6.0, (800.0, 800.0, 30.0), 90.0, 0.0, lambda t: None)
    f.advance(60.0)
    arrived: list[float] = []
    f.rtl(60.0, 100.0, 0.0, arrived.append)
    f.advance(1e4)
    assert arrived and not f.landed
    track = samples(f, arrived[0] + 30.0, arrived[0] + 200.0)
    assert all(math.hypot(e, n) == as_flown(LOITER_RADIUS, 100.0) and up == pytest.approx(100.0)
               for e, n, up in track)


def item_at(v: MockVehicle, seq: int, command: int, east: float, north: float, alt: float,
            p1: float = 0.0, p3: float = 0.0) -> MissionItem:
    lat, lon = LocalFrame(v.home[0], v.home[1]).to_latlon(east, north)
    return MissionItem(seq, 3, command, param1=p1, param3=p3, x=round(float(lat) * 1e7),
                       y=round(float(lon) * 1e7), z=alt)


def home_item(v: MockVehicle) -> MissionItem:
    return MissionItem(0, 0, 16, x=round(v.home[0] * 1e7), y=round(v.home[1] * 1e7), z=v.home[2])


def test_the_plane_flavour_names_itself_and_takes_its_mode_numbers() -> None:
    with MockVehicle(autopilot="arduplane", speedup=50, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        hb = gcs.wait_booted()
        assert hb is not None and hb.type == mavlink.MAV_TYPE_FIXED_WING
        assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.custom_mode == PLANE_MODES["MANUAL"]
        assert v.wait_for(lambda veh: veh.sim_time > veh.prearm_s, 5)
        for name in ("GUIDED", "LOITER", "AUTO", "TAKEOFF", "RTL", "MANUAL"):
            assert gcs.command(DO_SET_MODE, 1, PLANE_MODES[name]) == 0, name
            assert gcs.wait("HEARTBEAT", where=lambda m, n=name: m.custom_mode == PLANE_MODES[n]) is not None
        assert gcs.command(DO_SET_MODE, 1, 9) == mavlink.MAV_RESULT_FAILED  # copter LAND: no such mode
        assert gcs.command(21) == mavlink.MAV_RESULT_UNSUPPORTED  # NAV_LAND as a command: no LAND mode
        assert gcs.command(ARM, 1) == 0  # any mode is armable
        assert gcs.command(22, 0, 0, 0, 0, 0, 0, 30) == mavlink.MAV_RESULT_FAILED  # a quadplane's command
        gcs.mav.param_set_send(1, 1, b"WP_LOITER_RAD", 80.0, mavlink.MAV_PARAM_TYPE_INT32)
        echo = gcs.wait("PARAM_VALUE", where=lambda m: m.param_id == "WP_LOITER_RAD")
        assert echo is not None and echo.param_value == 80.0
        assert v.wait_for(lambda veh: veh.flight.wing.loiter_radius_m == 80.0, 2)  # the next loiter's circle
        gcs.close()


def test_a_mission_circles_its_loiter_returns_and_lands_by_nav_land() -> None:
    """Takeoff, a timed loiter at a cell centre, a waypoint and NAV_LAND, on the real mock."""
    with MockVehicle(autopilot="arduplane", speedup=200, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        centre = (600.0, 0.0)
        items = [home_item(v), item_at(v, 1, 22, 0, 0, 40.0),
                 item_at(v, 2, 19, *centre, 40.0, p1=90.0),
                 item_at(v, 3, 16, 300, -300, 30.0),
                 item_at(v, 4, 21, 0, -600, 0.0)]
        assert gcs.upload(items) == 0
        assert v.wait_for(lambda veh: veh.sim_time > veh.prearm_s, 5)
        assert gcs.command(DO_SET_MODE, 1, PLANE_MODES["GUIDED"]) == 0
        assert gcs.command(ARM, 1) == 0
        assert gcs.command(MISSION_START) == 0
        radii, sectors = [], set()
        # 72 m at the 1800-m default field, settled ~76 m out at 12 m/s (the SITL airframe's)
        circle = v.flight.wing.settled_radius(LOITER_RADIUS, 40.0, v.flight.speed())
        assert v.wait_for(lambda veh: veh.mission_current == 2, 10)
        while v.mission_current == 2:
            e, n, up = v.position_enu()
            distance = math.hypot(e - centre[0], n - centre[1])
            if distance < circle + 1.0:  # on the circle (before it: on the way there)
                radii.append(distance)
                sectors.add(int(math.degrees(math.atan2(e - centre[0], n - centre[1])) // 45))
            time.sleep(0.002)
        assert len(radii) > 10 and max(abs(r - circle) for r in radii) < 1.0
        assert len(sectors) == 8  # all the way round (90 s at 12 m/s round 60 m: nearly three turns)
        assert v.wait_for(lambda veh: not veh.armed, 20)  # touched down, LAND_DISARMDELAY later
        e, n, up = v.position_enu()
        assert up == 0.0 and math.hypot(e - 0.0, n + 600.0) < 1.0
        assert [s for s, _ in v.reached_log] == [1, 2, 3, 4]
        # A LAND is never verified: the mission is still on it, in its landing sequence, and
        # AP_Arming_Plane will not arm a plane whose mission does not go on with a takeoff.
        assert v.mission_current == 4
        assert gcs.command(ARM, 1) == mavlink.MAV_RESULT_FAILED
        gcs.drain()
        assert "Arm: In landing sequence" in gcs.statustexts
        assert gcs.command(DO_SET_MISSION_CURRENT, 1) == 0  # AP_Mission::set_current_cmd clears it
        assert gcs.command(ARM, 1) == 0
        gcs.close()


def test_a_manual_mode_on_the_ground_resets_a_mission_left_in_its_landing_sequence() -> None:
    with MockVehicle(autopilot="arduplane", speedup=400, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        items = [home_item(v), item_at(v, 1, 22, 0, 0, 30.0), item_at(v, 2, 21, 0, -400, 0.0)]
        assert gcs.upload(items) == 0
        assert v.wait_for(lambda veh: veh.sim_time > veh.prearm_s, 5)
        assert gcs.command(DO_SET_MODE, 1, PLANE_MODES["AUTO"]) == 0
        assert gcs.command(ARM, 1) == 0
        assert v.wait_for(lambda veh: not veh.armed, 30)  # landed, LAND_DISARMDELAY later
        assert gcs.command(DO_SET_MODE, 1, PLANE_MODES["GUIDED"]) == 0  # navigates: nothing reset
        assert gcs.command(ARM, 1) == mavlink.MAV_RESULT_FAILED
        assert gcs.command(DO_SET_MODE, 1, PLANE_MODES["MANUAL"]) == 0
        gcs.drain()
        assert "In landing sequence: mission reset" in gcs.statustexts
        assert gcs.command(ARM, 1) == 0
        gcs.close()


def test_rtl_mode_circles_over_home_and_the_end_of_a_mission_is_an_rtl() -> None:
    with MockVehicle(autopilot="arduplane", speedup=400, prearm_s=0.5) as v:
        gcs = RawGcs(v.port())
        items = [home_item(v), item_at(v, 1, 22, 0, 0, 40.0), item_at(v, 2, 16, 900, 900, 40.0)]
        assert gcs.upload(items) == 0
        assert v.wait_for(lambda veh: veh.sim_time > veh.prearm_s, 5)
        assert gcs.command(DO_SET_MODE, 1, PLANE_MODES["AUTO"]) == 0
        assert gcs.command(ARM, 1) == 0  # armed in AUTO, it takes off
        assert v.wait_for(lambda veh: veh.mode == "RTL", 10)  # "Mission complete, changing mode to RTL"
        circle = v.flight.wing.settled_radius(LOITER_RADIUS, 100.0, v.flight.speed())
        assert v.wait_for(lambda veh: abs(math.hypot(*veh.position_enu()[:2]) - circle) < 0.5
                          and veh.position_enu()[2] > 99.0, 10)
        rings = []
        for _ in range(30):
            e, n, up = v.position_enu()
            rings.append((math.hypot(e, n), up))
            v.wait_for(lambda veh: False, 0.02)
        assert all(abs(r - circle) < 0.5 and up == pytest.approx(100.0) for r, up in rings)
        assert v.armed and not v.landed
        gcs.close()


def test_uavmon_holds_a_fixed_wing_over_a_cell_with_a_loiter_and_a_copter_with_a_waypoint() -> None:
    area = NetworkArea(Grid.square(4, 10_000.0), LocalFrame(0.29, 36.90))
    plane, copter = (flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, t)
                     for t in (mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_TYPE_QUADROTOR))
    assert plane.holds_by_circling and plane.hold_circle_radius_m == LOITER_RADIUS
    assert not copter.holds_by_circling and copter.hold_circle_radius_m == 0.0
    holds = {mavlink.MAV_CMD_NAV_LOITER_TIME: plane, mavlink.MAV_CMD_NAV_WAYPOINT: copter}
    for command, flavour in holds.items():
        items = FlightItems(area, 40.0, 2.0, flavour.storage_kind, flavour.holds_by_circling)
        held, passed = items.waypoint(5, 120.0), items.waypoint(5, 0.0)
        assert (held.command, held.param1) == (command, 120.0)
        assert passed.command == mavlink.MAV_CMD_NAV_WAYPOINT
