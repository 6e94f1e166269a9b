"""QGroundControl `.plan`: exact round trip, the keys QGC writes, and a clear error with the
line for each malformed plan."""

from __future__ import annotations

import json
import math

import pytest
from mission_samples import sample_mission

from uavmon.errors import BadInput
from uavmon.mission.qgc_plan import format_plan, parse_plan, read_plan, write_plan


def test_round_trip_is_exact(tmp_path):
    mission = sample_mission(firmware="px4")
    path = tmp_path / "tour.plan"
    write_plan(path, mission)
    back = read_plan(path)
    assert back == mission  # items, home, fence, speeds, firmware
    assert back.items == mission.items and back.fence == mission.fence


def test_document_has_qgc_keys_and_values():
    mission = sample_mission()
    doc = json.loads(format_plan(mission))
    assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1, "uavmon")
    m = doc["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 3, 2)
    assert m["cruiseSpeed"] == pytest.approx(1000 / 60, abs=1e-5) == m["hoverSpeed"]
    assert m["plannedHomePosition"] == [mission.home.lat_deg, mission.home.lon_deg, 1745]
    first = m["items"][0]
    assert set(first) == {"autoContinue", "command", "doJumpId", "frame", "params", "type"}
    assert first["type"] == "SimpleItem" and first["command"] == 22 and first["frame"] == 6
    assert first["params"][3] is None  # NaN yaw, written as QGC writes it
    assert first["params"][4:6] == [mission.items[0].lat_deg, mission.items[0].lon_deg]
    assert [it["doJumpId"] for it in m["items"]] == list(range(1, len(mission.items) + 1))
    fence = doc["geoFence"]
    assert fence["version"] == 2 and fence["circles"] == []
    assert fence["polygons"][0]["inclusion"] is True and fence["polygons"][0]["version"] == 1
    assert len(fence["polygons"][0]["polygon"]) == 16  # 4 per edge on a 4x4 grid
    assert doc["rallyPoints"] == {"points": [], "version": 2}


def _plan_text(edit) -> str:
    doc = json.loads(format_plan(sample_mission()))
    edit(doc)
    return json.dumps(doc, indent=4, sort_keys=True)


def _line_of(text: str, needle: str | tuple[str, int, int]) -> int:
    """Line of `needle`, or of its nth occurrence shifted by some lines: (needle, nth, shift)."""
    needle, nth, shift = (needle, 0, 0) if isinstance(needle, str) else needle
    start = -1
    for _ in range(nth + 1):
        start = text.index(needle, start + 1)
    return text[:start].count("\n") + 1 + shift


def _set(path, value):
    def edit(doc):
        target = doc
        for part in path[:-1]:
            target = target[part]
        target[path[-1]] = value
    return edit


def _delete(path):
    def edit(doc):
        target = doc
        for part in path[:-1]:
            target = target[part]
        del target[path[-1]]
    return edit


MALFORMED = [
    ("wrong fileType", _set(("fileType",), "Mission"), '"fileType"', 'fileType: expected "Plan"'),
    ("missing mission key", _delete(("mission", "items", 2, "command")), ('"autoContinue"', 2, -1),
     "mission.items[2]: missing key 'command'"),
    ("params of 6", _set(("mission", "items", 3, "params"), [0, 0, 0, 0, 0.5, 36.5]), ('"params"', 3, 0),
     "mission.items[3].params: expected 7 values, got 6"),
    ("non-numeric lat", _set(("mission", "items", 3, "params", 4), "north"), '"north"',
     "mission.items[3].params[4]: expected degrees, got a string"),
    ("lat 95", _set(("mission", "items", 3, "params", 4), 95.0), "95.0",
     "mission.items[3].params[4]: 95.0 is outside [-90, 90]"),
    ("frame as text", _set(("mission", "items", 0, "frame"), "6"), '"6"',
     "mission.items[0].frame: expected an integer, got a string"),
    ("unknown frame", _set(("mission", "items", 0, "frame"), 7), '"frame": 7',
     "mission.items[0].frame: unknown MAV_FRAME 7"),
    ("autoContinue as 1", _set(("mission", "items", 1, "autoContinue"), 1), '"autoContinue": 1',
     "mission.items[1].autoContinue: expected true or false, got a number"),
    ("complex item", _set(("mission", "items", 2, "type"), "ComplexItem"), '"ComplexItem"',
     "'ComplexItem' items (surveys"),
    ("home of 2", _set(("mission", "plannedHomePosition"), [0.5, 36.5]), '"plannedHomePosition"',
     "mission.plannedHomePosition: expected [lat, lon, alt]"),
    ("fence lon 200", _set(("geoFence", "polygons", 0, "polygon", 2), [0.5, 200.0]), "200.0",
     "geoFence.polygons[0].polygon[2][1]: 200.0 is outside [-180, 180]"),
    ("mission version 1", _set(("mission", "version"), 1), ('"vehicleType": 2', 0, 1),
     "mission.version: only mission version 2 is known"),
]


@pytest.mark.parametrize(("case", "edit", "needle", "message"), MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_plan_names_line_and_key(case, edit, needle, message):
    text = _plan_text(edit)
    with pytest.raises(BadInput) as caught:
        parse_plan(text, "bad.plan")
    error = str(caught.value)
    assert message in error and "\n" not in error
    assert error.startswith(f"bad.plan:{_line_of(text, needle)}: ")


def test_json_syntax_error_has_line_and_column():
    text = format_plan(sample_mission())
    broken = text.replace('"command": 16,', '"command": 16', 1)
    with pytest.raises(BadInput) as caught:
        parse_plan(broken, "bad.plan")
    line = _line_of(broken, ('"command": 16', 0, 1))
    assert str(caught.value).startswith(f"bad.plan:{line}:")
    assert "JSON syntax error: Expecting ',' delimiter" in str(caught.value)


def test_nan_literal_is_not_json():
    text = format_plan(sample_mission()).replace("null", "NaN", 1)
    with pytest.raises(BadInput, match="NaN is not valid JSON"):
        parse_plan(text, "bad.plan")


def test_null_params_read_as_nan():
    mission = parse_plan(format_plan(sample_mission()))
    assert math.isnan(mission.items[0].param4)
