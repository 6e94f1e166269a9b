"""Numbers in mission files: written the way ground stations write them, read back exactly.

Latitude/longitude are ints of 1e-7 degrees on the wire, so 8 decimals (Mission Planner's
format) always hold them; params and altitude are float32 on the wire, so a fixed format is
used when it reads back to the same float32 and the shortest exact digits otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from uavmon.errors import BadInput
from uavmon.mission.items import encode_deg, wire_float

FLOAT32_MAX = float(np.finfo(np.float32).max)


def format_deg(value_e7: int) -> str:
    """An int 1e7 coordinate as 8-decimal degrees (exact: the 8th decimal is always 0)."""
    sign = "-" if value_e7 < 0 else ""
    whole, frac = divmod(abs(int(value_e7)), 10_000_000)
    return f"{sign}{whole}.{frac:07d}0"


def format_wire_float(value: float, decimals: int) -> str:
    """`value` with `decimals` fixed decimals if that reads back exactly, else exact digits."""
    if math.isnan(value):
        return "NaN"  # the spelling every reader accepts (.NET, Qt, Python, C++)
    fixed = f"{value:.{decimals}f}"
    if wire_float(float(fixed)) == wire_float(value):
        return fixed
    return np.format_float_positional(np.float32(value), unique=True, trim="-")


def json_wire_float(value: float) -> float | int | None:
    """A float32 value for JSON: shortest decimal that reads back exactly; NaN as null."""
    if math.isnan(value):
        return None
    short = float(np.format_float_positional(np.float32(value), unique=True, trim="-"))
    return int(short) if short.is_integer() and abs(short) < 2**53 else short


def _number(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise BadInput(f"{what}: not a number: {text!r}") from None


def parse_wire_float(text: str, what: str, allow_nan: bool = True) -> float:
    """Parse a float32 field; `what` is the error prefix (file:line: field 'name')."""
    return checked_wire_float(_number(text, what), what, allow_nan)


def parse_deg(text: str, what: str, limit: float) -> int:
    """Parse a latitude (limit 90) or longitude (limit 180) in degrees to int 1e7."""
    return checked_deg(_number(text, what), what, limit)


def checked_wire_float(value: float, what: str, allow_nan: bool = True) -> float:
    """A float that must fit float32 (and be finite unless NaN is allowed), as float32."""
    if math.isnan(value):
        if allow_nan:
            return value
        raise BadInput(f"{what}: NaN is not allowed here")
    if math.isinf(value) or abs(value) > FLOAT32_MAX:
        raise BadInput(f"{what}: {value!r} does not fit a MAVLink float")
    return wire_float(value)


def checked_deg(value: float, what: str, limit: float) -> int:
    """A latitude (limit 90) or longitude (limit 180) in degrees to int 1e7, range-checked."""
    if not math.isfinite(value):
        raise BadInput(f"{what}: {value!r} is not a finite number of degrees")
    if not -limit <= value <= limit:
        raise BadInput(f"{what}: {value!r} is outside [-{limit:g}, {limit:g}]")
    return encode_deg(value)
