"""From cells to items: the mission's shape, its options, and the safety checks that refuse
(never trim or clamp) a mission breaking a limit."""

from __future__ import annotations

import dataclasses
import math

import pytest
from mission_samples import SERPENTINE, area_4x4, sample_mission

from uavmon.errors import BadInput
from uavmon.mission.builder import MissionOptions, build_mission
from uavmon.mission.items import encode_deg
from uavmon.mission.safety import Limits, check_mission


def test_shape_of_a_tour():
    area = area_4x4()
    mission = sample_mission()
    commands = [item.command for item in mission.items]
    # takeoff, speed, 17 waypoints (18 cells, one stay merged), RTL
    assert commands == [22, 178] + [16] * 17 + [20]
    assert [i.seq for i in mission.items] == list(range(len(mission.items)))
    takeoff, speed, first = mission.items[:3]
    assert (takeoff.x, takeoff.y) == (mission.home.x, mission.home.y) == (first.x, first.y)
    home_lat, home_lon = area.centre_latlon(0)
    assert (mission.home.x, mission.home.y) == (encode_deg(home_lat), encode_deg(home_lon))
    assert takeoff.z == 100.0 and takeoff.frame == 6 and math.isnan(takeoff.param4)
    assert (speed.frame, speed.param1, speed.param3) == (2, 1.0, -1.0)
    assert speed.param2 == pytest.approx(1000 / 60, rel=1e-6)
    waypoints = mission.items[2:-1]
    cells = [area.cells_of_latlon(w.lat_deg, w.lon_deg) for w in waypoints]
    assert cells == [c for i, c in enumerate(SERPENTINE) if i == 0 or SERPENTINE[i - 1] != c]
    holds = [w.param1 for w in waypoints]
    assert holds[cells.index(5)] == 30.0 + 60.0 and holds.count(30.0) == 16  # the stay adds a round
    assert {w.param2 for w in waypoints} == {20.0} and {w.frame for w in waypoints} == {6}
    assert mission.items[-1].frame == 2 and len(mission.fence) == 16 and len(mission.cells) == 16


def test_loiter_end_terrain_frame_and_no_speed_item():
    mission = sample_mission(end="loiter", altitude_frame="terrain", speed_mps=None)
    assert [i.command for i in mission.items][:2] == [22, 16]
    last, before = mission.items[-1], mission.items[-2]
    assert last.command == 17 and (last.x, last.y) == (before.x, before.y)
    assert {i.frame for i in mission.items} == {11}
    assert mission.cruise_speed_mps is None


def test_altitude_above_the_limit_is_refused():
    with pytest.raises(BadInput, match=r"item 0 \(NAV_TAKEOFF\): altitude 121 m above home is outside "
                                       r"\[0, 120\] m"):
        sample_mission(alt_m=121.0)
    mission = sample_mission(alt_m=150.0, limits=Limits(alt_limit_m=200.0))
    assert mission.items[0].z == 150.0


def test_too_many_items_is_an_error_not_a_truncation():
    with pytest.raises(BadInput, match="the mission has 20 items, more than the limit of 19 "
                                       r"\(--max-items\); refusing rather than truncating it"):
        sample_mission(limits=Limits(max_items=19))
    assert len(sample_mission(limits=Limits(max_items=20)).items) == 20


def test_positions_outside_the_area_or_fence_are_refused():
    mission = sample_mission()
    far = dataclasses.replace(mission.items[5], x=mission.items[5].x + 5_000_000)  # 0.5 deg north
    moved = dataclasses.replace(mission, items=(*mission.items[:5], far, *mission.items[6:]))
    with pytest.raises(BadInput, match=r"item 5 \(NAV_WAYPOINT\): position .* is outside the network area "
                                       r"\(100 x 100 km around 0.293000, 36.899000\)"):
        check_mission(moved, area=area_4x4())
    with pytest.raises(BadInput, match=r"item 5 \(NAV_WAYPOINT\): .* outside the mission's inclusion fence"):
        check_mission(moved)
    check_mission(mission)  # inside its own fence
    check_mission(dataclasses.replace(moved, fence=()))  # nothing to check positions against


def test_sea_level_altitudes_need_a_known_home():
    mission = sample_mission(home_alt_amsl_m=None)
    amsl = dataclasses.replace(mission.items[3], frame=0, z=1800.0)
    changed = dataclasses.replace(mission, items=(*mission.items[:3], amsl, *mission.items[4:]))
    with pytest.raises(BadInput, match="above sea level and the home altitude is unknown"):
        check_mission(changed)
    known = dataclasses.replace(changed, home=dataclasses.replace(mission.home, alt_amsl_m=1745.0))
    check_mission(known)  # 55 m above home
    too_high = dataclasses.replace(known, home=dataclasses.replace(mission.home, alt_amsl_m=1600.0))
    with pytest.raises(BadInput, match="altitude 200 m above home"):
        check_mission(too_high)


@pytest.mark.parametrize(("options", "message"), [
    ({"end": "land"}, "--end: expected rtl or loiter, got 'land'"),
    ({"altitude_frame": "amsl"}, "--frame: expected relative or terrain, got 'amsl'"),
    ({"alt_m": -5.0}, "--alt: expected metres > 0, got -5.0"),
    ({"hold_s": math.nan}, "--hold: expected seconds >= 0, got nan"),
    ({"speed_mps": 0.0}, "--speed: expected m/s > 0, got 0.0"),
    ({"firmware": "inav"}, "--firmware: expected ardupilot or px4, got 'inav'"),
])
def test_bad_options_are_named(options, message):
    with pytest.raises(BadInput, match=message.replace("(", r"\(").replace(")", r"\)")):
        MissionOptions(**options)


def test_bad_cells_are_named():
    with pytest.raises(BadInput, match="cell sequence: entry 2 is 16, not a cell of a 16-cell grid"):
        build_mission([0, 1, 16], area_4x4())
    with pytest.raises(BadInput, match="cell sequence: empty"):
        build_mission([], area_4x4())


def test_home_option_and_the_fence_across_the_antimeridian():
    area = area_4x4(origin=(-16.5, 179.95), side_m=40_000.0)  # Fiji: the area spans +/-180
    lat, lon = area.centre_latlon(5)
    mission = build_mission(SERPENTINE, area, MissionOptions(home_latlon=(lat, lon)))
    assert (mission.home.x, mission.home.y) == (encode_deg(lat), encode_deg(lon))
    assert {i.y > 0 for i in mission.items if i.frame == 6} == {True, False}  # both sides of 180
    check_mission(mission)  # every item inside its own fence
    with pytest.raises(BadInput, match=r"--home: .* is outside the network area"):
        build_mission(SERPENTINE, area, MissionOptions(home_latlon=(lat + 1.0, lon)))
    assert area.centres_lla(100.0)[5].tolist() == [lat, lon, 100.0]
