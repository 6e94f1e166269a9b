"""`.waypoints` (QGC WPL 110): exact round trip, Mission Planner layout, tolerant reading,
one clear error per malformed line, and pymavlink's own loader agreeing with us."""

from __future__ import annotations

import math

import pytest
from mission_samples import sample_mission

from uavmon.errors import BadInput
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import encode_deg, wire_float
from uavmon.mission.waypoints import format_waypoints, parse_waypoints, read_waypoints, write_waypoints


def test_round_trip_is_exact(tmp_path):
    mission = sample_mission()
    path = tmp_path / "tour.waypoints"
    write_waypoints(path, mission)
    back = read_waypoints(path)
    assert back.items == mission.items
    assert back.home == mission.home
    assert [(i.x, i.y) for i in back.items] == [(i.x, i.y) for i in mission.items]


def test_layout_is_mission_planners():
    text = format_waypoints(sample_mission())
    assert "\r" not in text and text.endswith("\n")
    lines = text.split("\n")[:-1]
    assert lines[0] == "QGC WPL 110"
    home = lines[1].split("\t")
    assert home[:8] == ["0", "1", "0", "16", "0", "0", "0", "0"] and home[11] == "1"
    assert home[10] == "1745.000000"
    for seq, line in enumerate(lines[1:]):
        fields = line.split("\t")
        assert len(fields) == 12 and int(fields[0]) == seq
        assert len(fields[8].split(".")[1]) == 8 and len(fields[9].split(".")[1]) == 8


def test_unknown_home_altitude_is_written_as_zero_and_read_as_unknown():
    mission = sample_mission(home_alt_amsl_m=None)
    text = format_waypoints(mission)
    assert text.split("\n")[1].split("\t")[10] == "0.000000"
    assert parse_waypoints(text).home.alt_amsl_m is None


def test_reader_is_tolerant():
    text = ("\ufeffQGC   WPL 110\r\n# saved by hand\r\n\r\n"
            "0 1 0 16 0 0 0 0 0.5 36.5 1500 1\r\n"
            "  1\t0  6 22 0 0 0 NaN 0.5000001 36.5 100 1  \r\n"
            "# a comment between items\n"
            "2 0 6 16 5 2 0 nan -0.25 36.75 100.5 1")
    mission = parse_waypoints(text)
    assert [i.command for i in mission.items] == [22, 16]
    assert mission.items[0].x == 5_000_001 and mission.items[1].x == encode_deg(-0.25)
    assert math.isnan(mission.items[1].param4) and mission.items[1].param1 == 5.0
    assert mission.home.alt_amsl_m == 1500.0


def test_old_qgc_wpl_100_is_read():
    # seq frame action p3 p4 p1 p2 current lon lat alt yaw autocontinue (as pymavlink reads it)
    text = "QGC WPL 100\n0 3 24 0 0 0 0 1 36.5 0.5 30 0 1\n1 3 25 0 0 4 0 0 36.6 0.6 30 0 1\n"
    mission = parse_waypoints(text)
    assert [i.command for i in mission.items] == [22, 16]
    assert mission.items[1].x == 6_000_000 and mission.items[1].y == 366_000_000
    assert mission.items[1].param1 == 4.0 and mission.home is None


GOOD = ["QGC WPL 110", "0\t1\t0\t16\t0\t0\t0\t0\t0.5\t36.5\t0\t1",
        "1\t0\t6\t22\t0\t0\t0\t0\t0.5\t36.5\t100\t1", "2\t0\t6\t16\t0\t0\t0\t0\t0.6\t36.6\t100\t1"]


def _broken(line_index: int, fields: dict[int, str] | None = None, replace: str | None = None) -> str:
    lines = list(GOOD)
    if replace is not None:
        lines[line_index] = replace
    else:
        parts = lines[line_index].split("\t")
        for k, v in (fields or {}).items():
            parts[k] = v
        lines[line_index] = "\t".join(parts)
    return "\n".join(lines) + "\n"


MALFORMED = [
    ("wrong header", _broken(0, replace="QGC WPL 120"), ":1: expected the header 'QGC WPL 110'"),
    ("missing header", "\n".join(GOOD[1:]), ":1: expected the header"),
    ("11 fields", _broken(2, replace="1\t0\t6\t22\t0\t0\t0\t0\t0.5\t36.5\t100"), ":3: expected 12 fields"),
    ("non-numeric lat", _broken(3, {8: "north"}), ":4: field 'latitude': not a number: 'north'"),
    ("seq gap", _broken(3, {0: "3"}), ":4: field 'seq': expected 2, got 3 (gap)"),
    ("seq duplicate", _broken(3, {0: "1"}), ":4: field 'seq': expected 2, got 1 (duplicate)"),
    ("lat 95", _broken(3, {8: "95"}), ":4: field 'latitude': 95.0 is outside [-90, 90]"),
    ("lon 181", _broken(2, {9: "-181"}), ":3: field 'longitude': -181.0 is outside [-180, 180]"),
    ("unknown frame", _broken(2, {2: "7"}), ":3: field 'frame': unknown MAV_FRAME 7"),
    ("current flag 2", _broken(3, {1: "2"}), ":4: field 'current': must be 0 or 1, got 2"),
    ("autocontinue x", _broken(3, {11: "yes"}), ":4: field 'autocontinue': not an integer: 'yes'"),
    ("infinite alt", _broken(3, {10: "inf"}), ":4: field 'altitude': inf does not fit a MAVLink float"),
    ("home not a waypoint", _broken(1, {3: "22"}), ":2: field 'command': seq 0 is the home position"),
]


@pytest.mark.parametrize(("case", "text", "message"), MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_line_names_line_and_field(case, text, message):
    with pytest.raises(BadInput) as caught:
        parse_waypoints(text, "bad.waypoints")
    assert str(caught.value).startswith("bad.waypoints:")
    assert message in str(caught.value)
    assert "\n" not in str(caught.value)


def test_pymavlink_loader_reads_the_same_items(tmp_path):
    from pymavlink import mavwp

    for options in ({}, {"end": "loiter", "speed_mps": None, "altitude_frame": "terrain"}):
        mission = sample_mission(**options)
        path = tmp_path / "tour.waypoints"
        write_waypoints(path, mission)
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(path)) == len(mission.items) + 1
        home = loader.wp(0)
        assert (encode_deg(home.x), encode_deg(home.y), home.command) == (mission.home.x, mission.home.y, 16)
        for item, theirs in zip(mission.items, [loader.wp(i) for i in range(1, loader.count())], strict=True):
            assert isinstance(theirs, mavlink.MAVLink_mission_item_message)
            assert (theirs.seq - 1, theirs.frame, theirs.command, theirs.current, theirs.autocontinue) == (
                item.seq, item.frame, item.command, item.current, item.autocontinue)
            assert (encode_deg(theirs.x), encode_deg(theirs.y)) == (item.x, item.y)
            for mine, their in zip((*item.params, item.z),
                                   (theirs.param1, theirs.param2, theirs.param3, theirs.param4, theirs.z),
                                   strict=True):
                # pymavlink keeps the double it parsed; the wire carries it as float32
                assert (math.isnan(mine) and math.isnan(their)) or mine == wire_float(their)
