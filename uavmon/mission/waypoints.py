"""`.waypoints` files (QGC WPL 110), as Mission Planner writes them, read tolerantly.

Written: header `QGC WPL 110`, one line per item, 12 tab-separated fields
`seq current frame command p1 p2 p3 p4 lat lon alt autocontinue`, LF line ends, lat/lon with
8 decimals. Line 0 is home, `0 1 0 16 0 0 0 0 lat lon alt_amsl 1` (alt 0 when unknown), so
flight item k is written as seq k+1.

Read: any whitespace between fields, CRLF, `#` comment lines and blank lines, headers
`QGC WPL 110` and the older 13-field `QGC WPL 100` (column order as pymavlink reads it).
A malformed line raises `BadInput` naming the file, the line number and the field.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

from uavmon.atomic import write_text
from uavmon.errors import BadInput
from uavmon.mission.items import CMD_NAV_WAYPOINT, FRAME_GLOBAL, MissionItem
from uavmon.mission.mission import KNOWN_FRAMES, Home, Mission, frame_name
from uavmon.mission.numbers import format_deg, format_wire_float, parse_deg, parse_wire_float

HEADER_110 = "QGC WPL 110"
HEADER_100 = "QGC WPL 100"
FIELDS_110 = ("seq", "current", "frame", "command", "param1", "param2", "param3", "param4",
              "latitude", "longitude", "altitude", "autocontinue")
# QGC WPL 100 (QGroundControl 1.x): seq frame action param3 param4 param1 param2 current
# longitude latitude altitude (unused) autocontinue; actions were renumbered since.
FIELDS_100 = ("seq", "frame", "action", "param3", "param4", "param1", "param2", "current",
              "longitude", "latitude", "altitude", "yaw", "autocontinue")
ACTIONS_100 = {2: 22, 3: 20, 4: 21, 24: 22, 26: 21, 25: 16, 27: 17}


# -- writing ------------------------------------------------------------------------------
def _line(seq: int, item: MissionItem) -> str:
    fields = [
        str(seq), str(item.current), str(item.frame), str(item.command),
        *(format_wire_float(p, 8) for p in item.params),
        format_deg(item.x), format_deg(item.y), format_wire_float(item.z, 6), str(item.autocontinue),
    ]
    return "\t".join(fields)


def format_waypoints(mission: Mission) -> str:
    """The text of a `.waypoints` file for `mission` (needs a home: line 0 is home)."""
    if mission.home is None:
        raise BadInput("a .waypoints file starts with the home position, and this mission has none "
                       "(give one with --home LAT,LON)")
    home = mission.home
    lines = [HEADER_110,
             "\t".join(["0", "1", str(FRAME_GLOBAL), str(CMD_NAV_WAYPOINT), "0", "0", "0", "0",
                        format_deg(home.x), format_deg(home.y), format_wire_float(home.alt_or_zero, 6), "1"])]
    lines += [_line(i + 1, item) for i, item in enumerate(mission.items)]
    return "\n".join(lines) + "\n"


def write_waypoints(path: str | os.PathLike[str], mission: Mission) -> None:
    write_text(path, format_waypoints(mission))


# -- reading ------------------------------------------------------------------------------
def _content_lines(text: str) -> Iterator[tuple[int, str]]:
    """(line number, stripped text) of the lines that are neither blank nor comments."""
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if line and not line.startswith("#"):
            yield number, line


def _int_field(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise BadInput(f"{what}: not an integer: {text!r}") from None


def _flag_field(text: str, what: str) -> int:
    value = _int_field(text, what)
    if value not in (0, 1):
        raise BadInput(f"{what}: must be 0 or 1, got {value}")
    return value


def _parse_fields(values: dict[str, str], at: str, version: str) -> tuple[int, MissionItem]:
    """One line's fields (by name) to (seq as written, item); checks every field."""
    def what(name: str) -> str:
        return f"{at}: field '{name}'"

    seq = _int_field(values["seq"], what("seq"))
    frame = _int_field(values["frame"], what("frame"))
    if frame not in KNOWN_FRAMES:
        known = ", ".join(f"{f} ({frame_name(f)})" for f in sorted(KNOWN_FRAMES))
        raise BadInput(f"{what('frame')}: unknown MAV_FRAME {frame} (known: {known})")
    if version == HEADER_100:
        action = _int_field(values["action"], what("action"))
        if action not in ACTIONS_100:
            raise BadInput(f"{what('action')}: unknown QGC WPL 100 action {action}")
        command = ACTIONS_100[action]
    else:
        command = _int_field(values["command"], what("command"))
        if not 0 <= command <= 65535:
            raise BadInput(f"{what('command')}: {command} is not a MAV_CMD (0..65535)")
    params = [parse_wire_float(values[f"param{i}"], what(f"param{i}")) for i in range(1, 5)]
    lat = parse_deg(values["latitude"], what("latitude"), 90.0)
    lon = parse_deg(values["longitude"], what("longitude"), 180.0)
    alt = parse_wire_float(values["altitude"], what("altitude"), allow_nan=False)
    item = MissionItem(
        seq=seq, frame=frame, command=command, param1=params[0], param2=params[1],
        param3=params[2], param4=params[3], x=lat, y=lon, z=alt,
        current=_flag_field(values["current"], what("current")),
        autocontinue=_flag_field(values["autocontinue"], what("autocontinue")),
    )
    return seq, item


def parse_waypoints(text: str, path: str | os.PathLike[str] = "<text>") -> Mission:
    """Parse `.waypoints` text into a Mission (home from line 0 for QGC WPL 110)."""
    lines = _content_lines(text.lstrip("\ufeff"))
    first = next(lines, None)
    if first is None:
        raise BadInput(f"{path}: empty file: expected the header {HEADER_110!r}")
    number, header_text = first
    header = " ".join(header_text.split())
    if header not in (HEADER_110, HEADER_100):
        raise BadInput(f"{path}:{number}: expected the header {HEADER_110!r} (or {HEADER_100!r}), "
                       f"got {header_text[:40]!r}")
    names = FIELDS_110 if header == HEADER_110 else FIELDS_100
    parsed: list[tuple[int, MissionItem]] = []
    for expected, (number, line) in enumerate(lines):
        at = f"{path}:{number}"
        values = line.split()
        if len(values) != len(names):
            raise BadInput(f"{at}: expected {len(names)} fields ({' '.join(names)}), got {len(values)}")
        seq, item = _parse_fields(dict(zip(names, values, strict=True)), at, header)
        if seq != expected:
            kind = "duplicate" if seq < expected else "gap"
            raise BadInput(f"{at}: field 'seq': expected {expected}, got {seq} ({kind})")
        parsed.append((number, item))
    if header == HEADER_100:
        return Mission(items=tuple(item.renumbered(i) for i, (_, item) in enumerate(parsed)))
    if not parsed:
        raise BadInput(f"{path}: no home line (seq 0) after the header")
    home_line, home_item = parsed[0]
    if home_item.command not in (0, CMD_NAV_WAYPOINT):
        raise BadInput(f"{path}:{home_line}: field 'command': seq 0 is the home position and must be "
                       f"NAV_WAYPOINT (16), got {home_item.command}")
    home = Home(home_item.x, home_item.y, home_item.z if home_item.z != 0.0 else None)
    items = tuple(item.renumbered(i) for i, (_, item) in enumerate(parsed[1:]))
    return Mission(items=items, home=home, firmware=None)


def read_waypoints(path: str | os.PathLike[str]) -> Mission:
    return parse_waypoints(read_text_file(path), path)


def read_text_file(path: str | os.PathLike[str]) -> str:
    """A mission file's text, with unreadable or non-UTF-8 files as one-line errors."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except IsADirectoryError:
        raise BadInput(f"{path}: is a directory, not a mission file") from None
    except OSError as exc:
        raise BadInput(f"{path}: cannot read: {exc.strerror}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise BadInput(f"{path}:{line}: not UTF-8 text (byte 0x{data[exc.start]:02x})") from None
