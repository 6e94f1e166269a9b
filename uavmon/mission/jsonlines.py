"""JSON with the line of every value, so a bad value in a mission file is reported by line.

`json` reports syntax errors with a line and column but forgets where values came from.
`load_json_with_lines` parses with `json` (strict: no NaN/Infinity, which QGroundControl
never writes) and then walks the same text once more, recording the line on which each
value starts, keyed by its path such as ``("mission", "items", 3, "params", 4)``.
"""

from __future__ import annotations

import bisect
import json
import math
import re
from json.decoder import scanstring
from typing import Any

from uavmon.errors import BadInput
from uavmon.mission.numbers import checked_deg, checked_wire_float

Path = tuple[str | int, ...]

_WS = re.compile(r"[ \t\n\r]*")
_SCALAR = re.compile(r"-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?|true|false|null")


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


class _LineWalker:
    """Records the line of each value of already-validated JSON text."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.newlines = [i for i, ch in enumerate(text) if ch == "\n"]
        self.lines: dict[Path, int] = {}

    def line_at(self, offset: int) -> int:
        return bisect.bisect_right(self.newlines, offset - 1) + 1

    def skip(self, pos: int) -> int:
        return _WS.match(self.text, pos).end()

    def value(self, pos: int, path: Path) -> int:
        pos = self.skip(pos)
        self.lines[path] = self.line_at(pos)
        ch = self.text[pos]
        if ch == "{":
            return self.container(pos + 1, path, "}", keyed=True)
        if ch == "[":
            return self.container(pos + 1, path, "]", keyed=False)
        if ch == '"':
            return scanstring(self.text, pos + 1)[1]
        return _SCALAR.match(self.text, pos).end()

    def container(self, pos: int, path: Path, close: str, keyed: bool) -> int:
        index = 0
        pos = self.skip(pos)
        if self.text[pos] == close:
            return pos + 1
        while True:
            if keyed:
                pos = self.skip(pos)
                key, pos = scanstring(self.text, pos + 1)
                pos = self.skip(pos) + 1  # the colon
                pos = self.value(pos, (*path, key))
            else:
                pos = self.value(pos, (*path, index))
            index += 1
            pos = self.skip(pos)
            if self.text[pos] == close:
                return pos + 1
            pos += 1  # the comma


def load_json_with_lines(text: str, path: object) -> tuple[Any, dict[Path, int]]:
    """Parse JSON text; errors are `BadInput` with `path:line:column`."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise BadInput(f"{path}:{exc.lineno}:{exc.colno}: JSON syntax error: {exc.msg}") from None
    except ValueError as exc:
        raise BadInput(f"{path}: not valid JSON: {exc}") from None
    walker = _LineWalker(text)
    walker.value(0, ())
    return data, walker.lines


def format_path(path: Path) -> str:
    """``("mission", "items", 3)`` as ``mission.items[3]``."""
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


_TYPE_NAMES = {dict: "an object", list: "an array", str: "a string", bool: "true or false",
               float: "a number", int: "an integer"}


def json_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    return _TYPE_NAMES.get(type(value), type(value).__name__)


class JsonReader:
    """Typed access to parsed JSON, every error naming the file, the line and the key path."""

    def __init__(self, data: Any, lines: dict[Path, int], path: object) -> None:
        self.data = data
        self.lines = lines
        self.path = path

    def error(self, at: Path, message: str) -> BadInput:
        line = self.lines.get(at)
        while line is None and at:
            at = at[:-1]
            line = self.lines.get(at)
        return BadInput(f"{self.path}:{line or 1}: {message}")

    def raw(self, at: Path) -> Any:
        value = self.data
        for part in at:
            value = value[part]
        return value

    def get(self, at: Path, kind: type, required: bool = True, default: Any = None) -> Any:
        parent = self.raw(at[:-1])
        if isinstance(at[-1], str) and at[-1] not in parent:
            if required:
                raise self.error(at[:-1], f"{format_path(at[:-1])}: missing key {at[-1]!r}")
            return default
        value = parent[at[-1]]
        if not self._is(value, kind):
            raise self.error(at, f"{format_path(at)}: expected {_TYPE_NAMES[kind]}, "
                                 f"got {json_type(value)}")
        return value

    @staticmethod
    def _is(value: Any, kind: type) -> bool:
        if kind is float:
            return isinstance(value, (int, float)) and not isinstance(value, bool)
        if kind is int:
            return (isinstance(value, int) and not isinstance(value, bool)) or (
                isinstance(value, float) and value.is_integer())
        return isinstance(value, kind)

    def integer(self, at: Path, low: int, high: int) -> int:
        value = int(self.get(at, int))
        if not low <= value <= high:
            raise self.error(at, f"{format_path(at)}: {value} is outside {low}..{high}")
        return value

    def param(self, at: Path) -> float:
        """A MAVLink float param: a number, or null for NaN (QGroundControl's spelling)."""
        value = self.raw(at)
        if value is None:
            return math.nan
        if not self._is(value, float):
            raise self.error(at, f"{format_path(at)}: expected a number or null, got {json_type(value)}")
        try:
            return checked_wire_float(float(value), format_path(at))
        except BadInput as exc:
            raise self.error(at, str(exc)) from None

    def degrees(self, at: Path, limit: float) -> int:
        value = self.raw(at)
        if not self._is(value, float):
            raise self.error(at, f"{format_path(at)}: expected degrees, got {json_type(value)}")
        try:
            return checked_deg(float(value), format_path(at), limit)
        except BadInput as exc:
            raise self.error(at, str(exc)) from None

    def raw_int_param(self, at: Path) -> int:
        value = self.raw(at)
        if value is None:
            return 0
        if not self._is(value, int):
            raise self.error(at, f"{format_path(at)}: expected an integer for a non-global frame, "
                                 f"got {value!r}")
        return int(value)
