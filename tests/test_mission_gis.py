"""GeoJSON and KML: valid for GIS tools, and a mission comes back from them exactly; every
format converts into every other with the same items."""

from __future__ import annotations

import itertools
import json
import xml.etree.ElementTree as ET

import pytest
from mission_samples import sample_mission

from uavmon.errors import BadInput
from uavmon.mission.files import FORMATS, lost_parts, read_mission, write_mission
from uavmon.mission.geojson import format_geojson, parse_geojson
from uavmon.mission.kml import format_kml, parse_kml

VARIANTS = [{}, {"end": "loiter", "speed_mps": None, "altitude_frame": "terrain", "home_alt_amsl_m": None}]


@pytest.mark.parametrize("fmt", ["geojson", "kml"])
@pytest.mark.parametrize("options", VARIANTS, ids=["rtl", "loiter-terrain"])
def test_gis_round_trip_is_exact(tmp_path, fmt, options):
    mission = sample_mission(**options)
    path = tmp_path / f"tour.{fmt}"
    write_mission(path, mission)
    back = read_mission(path)
    assert back == mission
    assert [(c.cell, c.row, c.col) for c in back.cells] == [(c.cell, c.row, c.col) for c in mission.cells]


def _signed_area(ring):
    return sum(x1 * y2 - x2 * y1 for (x1, y1), (x2, y2) in itertools.pairwise(ring)) / 2


def test_geojson_follows_rfc7946():
    mission = sample_mission()
    doc = json.loads(format_geojson(mission))
    assert doc["type"] == "FeatureCollection"
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds.count("item") == len(mission.items) and kinds.count("cell") == 16
    assert kinds.count("path") == kinds.count("fence") == kinds.count("home") == 1
    for feature in doc["features"]:
        geometry = feature["geometry"]
        if geometry and geometry["type"] == "Polygon":
            ring = geometry["coordinates"][0]
            assert ring[0] == ring[-1] and _signed_area(ring) > 0  # closed, counter-clockwise
    path = next(f for f in doc["features"] if f["properties"]["kind"] == "path")
    lon, lat = path["geometry"]["coordinates"][0][:2]
    assert (lat, lon) == (mission.home.lat_deg, mission.home.lon_deg)  # [lon, lat] order
    waypoint = next(f for f in doc["features"] if f["properties"].get("command") == 16)
    assert waypoint["properties"]["seq"] == 2 and waypoint["properties"]["param1"] == 30


def test_kml_is_well_formed_kml_2_2():
    root = ET.fromstring(format_kml(sample_mission()))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    assert root.tag == "{http://www.opengis.net/kml/2.2}kml"
    line = root.find(".//k:LineString", ns)
    assert line.find("k:altitudeMode", ns).text == "relativeToGround"
    assert len(root.findall(".//k:Polygon", ns)) == 17  # the fence and 16 cells


def test_every_format_converts_into_every_other(tmp_path):
    mission = sample_mission(firmware="px4")
    names = list(FORMATS)
    current = mission
    for source, target in zip(names, [*names[1:], names[0]], strict=True):
        write_mission(tmp_path / f"a.{source}", current)
        current = read_mission(tmp_path / f"a.{source}")
        write_mission(tmp_path / f"b.{target}", current)
        assert read_mission(tmp_path / f"b.{target}").items == mission.items


def test_lost_parts_are_named():
    mission = sample_mission()
    assert lost_parts(mission, FORMATS["waypoints"]) == [
        "the geofence polygon", "the cruise/hover speeds", "the firmware type", "the grid cell outlines"]
    assert lost_parts(mission, FORMATS["plan"]) == ["the grid cell outlines"]
    assert lost_parts(mission, FORMATS["kml"]) == []


def _line(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


def test_geojson_errors_name_the_line():
    text = format_geojson(sample_mission())
    bad = text.replace("[36.7867037,0.6321397,100]", "[36.7867037,95.5,100]", 1)
    with pytest.raises(BadInput, match=r"coordinates\[1\]: 95.5 is outside \[-90, 90\]") as caught:
        parse_geojson(bad, "bad.geojson")
    assert str(caught.value).startswith(f"bad.geojson:{_line(bad, '95.5')}:")
    gap = text.replace('"seq":3,', '"seq":4,', 1)
    with pytest.raises(BadInput, match=r"item seq: expected 3, got 4 \(gap\)"):
        parse_geojson(gap, "bad.geojson")
    no_seq = text.replace('"seq":5,', "", 1)
    with pytest.raises(BadInput, match="missing key 'seq'") as caught:
        parse_geojson(no_seq, "bad.geojson")
    seq5_line = _line(text, '"seq":5,')
    assert str(caught.value).startswith(f"bad.geojson:{seq5_line}:")


def test_bare_path_is_refused_rather_than_invented():
    text = json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "LineString",
                                                            "coordinates": [[36.5, 0.5], [36.6, 0.6]]}}]})
    with pytest.raises(BadInput, match=r"no mission items .* none is invented"):
        parse_geojson(text, "drawn.geojson")


def test_kml_errors_name_the_line():
    text = format_kml(sample_mission())
    bad = text.replace("36.7867037,0.6321397,100", "36.7867037,north,100", 1)
    with pytest.raises(BadInput, match=r"coordinates: not numbers: '36\.7867037,north,100'") as caught:
        parse_kml(bad, "bad.kml")
    assert str(caught.value).startswith(f"bad.kml:{_line(bad, 'north')}:")
    broken = text.replace("</Folder>", "</Folde>", 1)
    with pytest.raises(BadInput, match=r"^bad.kml:\d+:\d+: XML syntax error: mismatched tag"):
        parse_kml(broken, "bad.kml")
    high = text.replace("36.7867037,0.6321397,100", "36.7867037,-91,100", 1)
    with pytest.raises(BadInput, match=r"latitude: -91.0 is outside \[-90, 90\]"):
        parse_kml(high, "bad.kml")
