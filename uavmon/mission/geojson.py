"""GeoJSON (RFC 7946) for QGIS and friends: the path, the waypoints, the fence and the grid.

A FeatureCollection with a foreign member `mission` (generator, firmware, speeds) and
features whose `properties.kind` says what they are: `home` (Point), `item` (Point at the
item's position with every MISSION_ITEM_INT field as properties; no geometry for items
without a position), `path` (LineString; altitudes relative to home), `fence` and `cell`
(Polygons, counter-clockwise). Coordinates are [lon, lat(, alt)] as RFC 7946 orders them.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any

from uavmon.atomic import write_text
from uavmon.errors import BadInput
from uavmon.mission import gis
from uavmon.mission.jsonlines import JsonReader, Path, format_path, load_json_with_lines
from uavmon.mission.mission import CellOutline, Home, Mission
from uavmon.mission.numbers import checked_wire_float
from uavmon.mission.waypoints import read_text_file


def _feature(properties: dict[str, Any], geometry: dict[str, Any] | None) -> dict[str, Any]:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def _polygon(ring: list[tuple[float, float]]) -> dict[str, Any]:
    return {"type": "Polygon", "coordinates": [[list(p) for p in ring]]}


def geojson_document(mission: Mission) -> dict[str, Any]:
    features = []
    if mission.home is not None:
        home = mission.home
        features.append(_feature(gis.home_properties(home),
                                 {"type": "Point", "coordinates": [home.lon_deg, home.lat_deg]}))
    for item in mission.items:
        position = gis.item_position(item)
        geometry = None if position is None else {"type": "Point", "coordinates": list(position)}
        features.append(_feature(gis.item_properties(item), geometry))
    path = gis.path_coordinates(mission)
    if len(path) >= 2:
        features.append(_feature({"kind": "path", "altitude_reference": "relative to home"},
                                 {"type": "LineString", "coordinates": [list(p) for p in path]}))
    if mission.fence:
        features.append(_feature({"kind": "fence", "inclusion": True}, _polygon(gis.fence_ring(mission))))
    for cell in mission.cells:
        features.append(_feature(gis.cell_properties(cell), _polygon(gis.closed_ring(cell.ring))))
    return {"type": "FeatureCollection", "name": "uavmon mission", "mission": gis.mission_properties(mission),
            "features": features}


def format_geojson(mission: Mission) -> str:
    """The document with one feature per line: small, and readable in a diff."""
    doc = geojson_document(mission)
    head = {k: v for k, v in doc.items() if k != "features"}
    lines = [json.dumps(f, allow_nan=False, separators=(",", ":")) for f in doc["features"]]
    opening = json.dumps(head, allow_nan=False)[:-1] + ', "features": [\n'
    return opening + ",\n".join(lines) + "\n]}\n"


def write_geojson(path: str | os.PathLike[str], mission: Mission) -> None:
    write_text(path, format_geojson(mission))


# -- reading ------------------------------------------------------------------------------
class _Properties:
    """`gis.FieldSource` over one feature's `properties` object."""

    def __init__(self, r: JsonReader, at: Path) -> None:
        self.r = r
        self.at = at
        self.values = r.get(at, dict)

    def has(self, name: str) -> bool:
        return name in self.values

    def _need(self, name: str) -> Path:
        if name not in self.values:
            raise self.r.error(self.at, f"{format_path(self.at)}: missing key {name!r}")
        return (*self.at, name)

    def integer(self, name: str, low: int, high: int) -> int:
        return self.r.integer(self._need(name), low, high)

    def param(self, name: str) -> float:
        return self.r.param(self._need(name))

    def text(self, name: str) -> str | None:
        return self.r.get((*self.at, name), str, required=False)

    def error(self, message: str) -> BadInput:
        return self.r.error(self.at, message)


def _point(r: JsonReader, at: Path, with_alt: bool) -> tuple[int, int, float]:
    """(x, y, z) of a Point geometry; z NaN when the point has no altitude."""
    if r.get((*at, "type"), str) != "Point":
        raise r.error((*at, "type"), f"{format_path(at)}.type: expected \"Point\"")
    coords_at = (*at, "coordinates")
    coords = r.get(coords_at, list)
    if len(coords) not in (2, 3) or (with_alt and len(coords) != 3):
        shape = "[lon, lat, alt]" if with_alt else "[lon, lat]"
        raise r.error(coords_at, f"{format_path(coords_at)}: expected {shape}")
    y = r.degrees((*coords_at, 0), 180.0)
    x = r.degrees((*coords_at, 1), 90.0)
    z = r.param((*coords_at, 2)) if len(coords) == 3 else math.nan
    return x, y, z


def _ring(r: JsonReader, at: Path) -> list[tuple[int, int]]:
    """A Polygon's outer ring as (lat, lon) * 1e7, closing vertex dropped."""
    ring_at = (*at, "coordinates", 0)
    r.get((*at, "coordinates"), list)
    ring = r.get(ring_at, list)
    if len(ring) < 4:
        raise r.error(ring_at, f"{format_path(ring_at)}: a polygon ring needs at least 4 positions")
    out = [(r.degrees((*ring_at, i, 1), 90.0), r.degrees((*ring_at, i, 0), 180.0)) for i in range(len(ring))]
    return out[:-1] if out[0] == out[-1] else out


def parse_geojson(text: str, path: str | os.PathLike[str] = "<text>") -> Mission:
    """Recover a mission from our GeoJSON (items must carry their `kind: item` properties)."""
    data, lines = load_json_with_lines(text.lstrip("\ufeff"), path)
    r = JsonReader(data, lines, path)
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise r.error(("type",) if isinstance(data, dict) else (), "expected a GeoJSON FeatureCollection")
    features = r.get(("features",), list)
    home = None
    fence: tuple[tuple[int, int], ...] = ()
    cells = []
    found = []
    for i in range(len(features)):
        at: Path = ("features", i)
        r.get(at, dict)
        has_props = isinstance(features[i].get("properties"), dict)
        props = _Properties(r, (*at, "properties")) if has_props else None
        kind = props.text("kind") if props else None
        geometry = features[i].get("geometry")
        geometry_at = (*at, "geometry")
        if kind == "item":
            position = None if geometry is None else _point(r, geometry_at, with_alt=True)
            found.append((gis.item_from_fields(props, position), props.error))
        elif kind == "home":
            x, y, _ = _point(r, geometry_at, with_alt=False)
            alt = props.param("alt_amsl_m") if props.has("alt_amsl_m") else math.nan
            home = Home(x, y, None if math.isnan(alt) else alt)
        elif kind == "fence":
            fence = tuple(_ring(r, geometry_at))
        elif kind == "cell":
            cells.append(CellOutline(props.integer("cell", 0, 10**7), props.integer("row", 0, 10**4),
                                     props.integer("col", 0, 10**4),
                                     tuple((a / 1e7, b / 1e7) for a, b in _ring(r, geometry_at))))
    meta = data.get("mission") if isinstance(data.get("mission"), dict) else {}

    def speed(key: str) -> float | None:
        value = meta.get(key)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise r.error(("mission", key), f"mission.{key}: expected a number, got {value!r}")
        return checked_wire_float(float(value), f"mission.{key}")

    return Mission(items=gis.ordered_items(found, path), home=home, fence=fence,
                   cruise_speed_mps=speed("cruise_speed_mps"), hover_speed_mps=speed("hover_speed_mps"),
                   firmware=gis.firmware_from(meta.get("firmware"), lambda m: r.error(("mission",), m)),
                   cells=tuple(cells))


def read_geojson(path: str | os.PathLike[str]) -> Mission:
    return parse_geojson(read_text_file(path), path)
