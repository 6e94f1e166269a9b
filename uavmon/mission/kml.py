"""KML 2.2 for Google Earth: the path, the waypoints, the fence and the grid.

The Document's ExtendedData holds generator, firmware and speeds; Placemarks hold home, one
mission item each (a Point at its position, every MISSION_ITEM_INT field in ExtendedData;
no geometry for items without a position), the flight path (LineString, altitudeMode
relativeToGround), the geofence and the grid cells (Polygons clamped to the ground).

KML altitude modes cannot say "relative to home": items in the relative frame are shown
relativeToGround, which is what they are over flat ground. The frame in ExtendedData, not
the altitude mode, is what the reader trusts.
"""

from __future__ import annotations

import math
import os
from xml.sax.saxutils import escape

from uavmon.atomic import write_text
from uavmon.errors import BadInput
from uavmon.mission import gis
from uavmon.mission.mission import GLOBAL_FRAMES, CellOutline, Home, Mission
from uavmon.mission.numbers import checked_deg, checked_wire_float
from uavmon.mission.waypoints import read_text_file
from uavmon.mission.xmltree import Node, parse_xml

ALTITUDE_MODES = {"relative": "relativeToGround", "terrain": "relativeToGround", "AMSL": "absolute"}
# (style id, line colour aabbggrr, line width, polygon fill)
STYLES = (("path", "ff00a5ff", 3, None), ("fence", "ff0000ff", 2, 0), ("cell", "99ffffff", 1, 0))


def _styles() -> str:
    out = []
    for name, colour, width, fill in STYLES:
        poly = "" if fill is None else f"<PolyStyle><fill>{fill}</fill></PolyStyle>"
        line = f"<LineStyle><color>{colour}</color><width>{width}</width></LineStyle>"
        out.append(f'  <Style id="{name}">{line}{poly}</Style>\n')
    return "".join(out)


# -- writing ------------------------------------------------------------------------------
def _value(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float) and math.isnan(value):
        return "NaN"
    return str(value)


def _extended(data: dict[str, object], indent: str) -> str:
    rows = "".join(f'<Data name="{escape(k)}"><value>{escape(_value(v))}</value></Data>'
                   for k, v in data.items())
    return f"{indent}<ExtendedData>{rows}</ExtendedData>\n"


def _coords(points: list[tuple[float, ...]]) -> str:
    return " ".join(",".join(repr(float(c)) if not float(c).is_integer() else str(int(c)) for c in p)
                    for p in points)


def _placemark(name: str, data: dict[str, object], geometry: str, style: str | None = None) -> str:
    style_xml = f"<styleUrl>#{style}</styleUrl>" if style else ""
    return (f"    <Placemark><name>{escape(name)}</name>{style_xml}\n"
            + _extended(data, "      ") + (f"      {geometry}\n" if geometry else "") + "    </Placemark>\n")


def _polygon(ring: list[tuple[float, float]]) -> str:
    return ("<Polygon><altitudeMode>clampToGround</altitudeMode><outerBoundaryIs><LinearRing><coordinates>"
            f"{_coords(ring)}</coordinates></LinearRing></outerBoundaryIs></Polygon>")


def _folder(name: str, body: list[str]) -> str:
    return f"  <Folder><name>{escape(name)}</name>\n" + "".join(body) + "  </Folder>\n"


def format_kml(mission: Mission) -> str:
    parts = ['<?xml version="1.0" encoding="UTF-8"?>\n', '<kml xmlns="http://www.opengis.net/kml/2.2">\n',
             "<Document><name>uavmon mission</name>\n", _extended(gis.mission_properties(mission), "  "),
             _styles()]
    home = mission.home
    if home is not None:
        point = f"<Point><coordinates>{_coords([(home.lon_deg, home.lat_deg)])}</coordinates></Point>"
        parts.append(_folder("Home", [_placemark("Home", gis.home_properties(home), point)]))
    placemarks = []
    for item in mission.items:
        props = gis.item_properties(item)
        position = gis.item_position(item)
        point = ""
        if position is not None:
            mode = ALTITUDE_MODES[GLOBAL_FRAMES[item.frame]]
            point = (f"<Point><altitudeMode>{mode}</altitudeMode>"
                     f"<coordinates>{_coords([position])}</coordinates></Point>")
        placemarks.append(_placemark(f"{item.seq} {props['command_name']}", props, point))
    parts.append(_folder("Mission items", placemarks))
    path = gis.path_coordinates(mission)
    if len(path) >= 2:
        line = (f"<LineString><tessellate>1</tessellate><altitudeMode>relativeToGround</altitudeMode>"
                f"<coordinates>{_coords(path)}</coordinates></LineString>")
        parts.append(_folder("Flight path", [_placemark("Flight path", {"kind": "path"}, line, "path")]))
    if mission.fence:
        parts.append(_folder("Geofence", [_placemark("Network area (inclusion fence)", {"kind": "fence"},
                                                     _polygon(gis.fence_ring(mission)), "fence")]))
    if mission.cells:
        parts.append(_folder("Network cells", [
            _placemark(f"cell {c.cell}", gis.cell_properties(c), _polygon(gis.closed_ring(c.ring)), "cell")
            for c in mission.cells]))
    parts.append("</Document>\n</kml>\n")
    return "".join(parts)


def write_kml(path: str | os.PathLike[str], mission: Mission) -> None:
    write_text(path, format_kml(mission))


# -- reading ------------------------------------------------------------------------------
class _Data:
    """`gis.FieldSource` over one Placemark's ExtendedData."""

    def __init__(self, node: Node, path: object) -> None:
        self.node = node
        self.path = path
        self.values: dict[str, tuple[str, int]] = {}
        extended = node.find("ExtendedData")
        for data in extended.findall("Data") if extended else []:
            value = data.find("value")
            self.values[data.attrs.get("name", "")] = ((value.text if value else "").strip(), data.line)

    def error(self, message: str, line: int | None = None) -> BadInput:
        return BadInput(f"{self.path}:{line or self.node.line}: {message}")

    def has(self, name: str) -> bool:
        return name in self.values

    def _raw(self, name: str) -> tuple[str, int]:
        if name not in self.values:
            raise self.error(f"Placemark: missing <Data name={name!r}>")
        return self.values[name]

    def integer(self, name: str, low: int, high: int) -> int:
        text, line = self._raw(name)
        try:
            value = int(text)
        except ValueError:
            raise self.error(f"Data {name!r}: not an integer: {text!r}", line) from None
        if not low <= value <= high:
            raise self.error(f"Data {name!r}: {value} is outside {low}..{high}", line)
        return value

    def param(self, name: str) -> float:
        text, line = self._raw(name)
        try:
            return checked_wire_float(float(text) if text else math.nan, f"Data {name!r}")
        except ValueError:
            raise self.error(f"Data {name!r}: not a number: {text!r}", line) from None
        except BadInput as exc:
            raise self.error(str(exc), line) from None

    def text(self, name: str) -> str | None:
        return self.values[name][0] if name in self.values else None


def _coordinates(node: Node, path: object) -> list[tuple[int, int, float]]:
    """(x, y, z) of every `lon,lat[,alt]` tuple of a <coordinates>; z NaN when absent."""
    out = []
    for token in node.text.split():
        parts = token.split(",")
        try:
            numbers = [float(p) for p in parts]
        except ValueError:
            raise BadInput(f"{path}:{node.line}: coordinates: not numbers: {token!r}") from None
        if len(numbers) not in (2, 3):
            raise BadInput(f"{path}:{node.line}: coordinates: expected lon,lat[,alt], got {token!r}")
        where = f"{path}:{node.line}: coordinates"
        z = checked_wire_float(numbers[2], where) if len(numbers) == 3 else math.nan
        out.append((checked_deg(numbers[1], f"{where}: latitude", 90.0),
                    checked_deg(numbers[0], f"{where}: longitude", 180.0), z))
    return out


def _geometry_coords(placemark: Node, tag: str, path: object) -> list[tuple[int, int, float]] | None:
    geometry = placemark.iter(tag)
    if not geometry:
        return None
    coords = geometry[0].iter("coordinates")
    if not coords:
        raise BadInput(f"{path}:{geometry[0].line}: <{tag}> without <coordinates>")
    return _coordinates(coords[0], path)


def parse_kml(text: str, path: str | os.PathLike[str] = "<text>") -> Mission:
    """Recover a mission from our KML (items must carry their ExtendedData)."""
    root = parse_xml(text.lstrip("\ufeff"), path)
    document = root.find("Document") if root.tag == "kml" else None
    if document is None:
        raise BadInput(f"{path}:{root.line}: expected <kml><Document>, got <{root.tag}>")
    home = None
    fence: tuple[tuple[int, int], ...] = ()
    cells = []
    found = []
    for placemark in document.iter("Placemark"):
        data = _Data(placemark, path)
        kind = data.text("kind")
        if kind == "item":
            points = _geometry_coords(placemark, "Point", path)
            found.append((gis.item_from_fields(data, points[0] if points else None), data.error))
        elif kind == "home":
            points = _geometry_coords(placemark, "Point", path)
            if not points:
                raise data.error("home Placemark without a Point")
            alt = data.param("alt_amsl_m") if data.has("alt_amsl_m") else math.nan
            home = Home(points[0][0], points[0][1], None if math.isnan(alt) else alt)
        elif kind in ("fence", "cell"):
            ring = _geometry_coords(placemark, "LinearRing", path)
            if not ring or len(ring) < 4:
                raise data.error(f"{kind} Placemark needs a closed polygon ring")
            vertices = [(x, y) for x, y, _ in ring[:-1]]
            if kind == "fence":
                fence = tuple(vertices)
            else:
                cells.append(CellOutline(data.integer("cell", 0, 10**7), data.integer("row", 0, 10**4),
                                         data.integer("col", 0, 10**4),
                                         tuple((x / 1e7, y / 1e7) for x, y in vertices)))
    meta = _Data(document, path)

    def speed(key: str) -> float | None:
        value = meta.param(key) if meta.has(key) else math.nan
        return None if math.isnan(value) else value

    return Mission(items=gis.ordered_items(found, path), home=home, fence=fence,
                   cruise_speed_mps=speed("cruise_speed_mps"), hover_speed_mps=speed("hover_speed_mps"),
                   firmware=gis.firmware_from(meta.text("firmware"), meta.error), cells=tuple(cells))


def read_kml(path: str | os.PathLike[str]) -> Mission:
    return parse_kml(read_text_file(path), path)
