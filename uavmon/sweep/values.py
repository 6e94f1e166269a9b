"""What `--param NAME=VALUES` may name and the syntaxes of VALUES.

VALUES is a comma-separated list whose items are single values or ranges:
- `a:b:step` — decimal range from a up to b inclusive (b counts when the last step lands
  within 1e-9 of a step of it). Computed in decimal arithmetic, so `0:1:0.2` gives exactly
  the strings `0, 0.2, 0.4, 0.6, 0.8, 1`: a swept ε of 0.6 is the float `simulate --epsilon 0.6` uses.
- `a..b` — whole numbers a, a+1, …, b.
- anything else — one value, passed to the option as typed (`4x5` for --grid).
Flags (align-starts, true-scale, keep-aspect) take true/false (yes/no, on/off, 1/0).
The option checks each value itself (`uavmon.sim.scenario_options`), so the same value is refused
with the same words by `simulate` and `sweep`.
"""

from __future__ import annotations

import re
from decimal import ROUND_FLOOR, Decimal, InvalidOperation

from uavmon.errors import BadInput

# --param name -> the argparse dest of the simulate option it sets.
SWEEPABLE: dict[str, str] = {
    "grid": "grid",
    "epsilon": "epsilon",
    "gamma": "gamma",
    "hours": "hours",
    "area-km": "area_km",
    "seed": "seed",
    "dt-stay": "dt_stay",
    "align-starts": "align_starts",
    "true-scale": "true_scale",
    "keep-aspect": "keep_aspect",
    "vehicle": "vehicle",
}
FLAGS = frozenset({"align-starts", "true-scale", "keep-aspect"})
# Simulate options that are swept by their own sweep option instead.
_ELSEWHERE = {"dataset": "repeat --dataset", "planner": "use --planner LIST", "runs": "use --runs N"}
MAX_VALUES = 10_000
_RANGE_TOL = Decimal("1e-9")
_INT_RANGE = re.compile(r"^(-?\d+)\.\.(-?\d+)$")
_TRUE = frozenset({"true", "yes", "on", "1"})
_FALSE = frozenset({"false", "no", "off", "0"})


def param_name(text: str, where: str) -> str:
    """The canonical name of a sweepable option (`dt_stay`, `--dt-stay` -> `dt-stay`)."""
    name = text.strip().lower().removeprefix("--").replace("_", "-")
    if name in _ELSEWHERE:
        raise BadInput(f"{where}: {name} is not a --param; {_ELSEWHERE[name]}")
    if name not in SWEEPABLE:
        raise BadInput(f"{where}: unknown parameter {text.strip()!r} (sweepable: {', '.join(SWEEPABLE)})")
    return name


def parse_param(text: str) -> tuple[str, list[str]]:
    """`epsilon=0:1:0.2` -> ("epsilon", ["0", "0.2", "0.4", "0.6", "0.8", "1"])."""
    where = f"--param {text}"
    name, sep, values = text.partition("=")
    if not sep or not name.strip():
        raise BadInput(f"{where}: expected NAME=VALUES, such as epsilon=0:1:0.2 or grid=2..8")
    name = param_name(name, where)
    return name, expand_values(name, values, where)


def expand_values(name: str, text: str, where: str) -> list[str]:
    """Every value of a VALUES list, in order, as option strings; repeats are refused."""
    items = [item.strip() for item in text.split(",")]
    if not text.strip() or any(not item for item in items):
        raise BadInput(f"{where}: empty value in {text!r}")
    values: list[str] = []
    for item in items:
        if name in FLAGS:
            values.append(flag_value(item, where))
        elif ":" in item:
            values.extend(decimal_range(item, where))
        elif ".." in item:
            values.extend(integer_range(item, where))
        else:
            values.append(item)
        if len(values) > MAX_VALUES:
            raise BadInput(f"{where}: more than {MAX_VALUES} values")
    seen = set()
    for value in values:
        if value in seen:
            raise BadInput(f"{where}: value {value!r} is given twice")
        seen.add(value)
    return values


def flag_value(text: str, where: str) -> str:
    """`yes` -> "true"; anything but a truth value is refused (flags have no ranges)."""
    word = text.strip().lower()
    if word in _TRUE:
        return "true"
    if word in _FALSE:
        return "false"
    raise BadInput(f"{where}: expected true or false, got {text!r}")


def decimal_range(text: str, where: str) -> list[str]:
    """`a:b:step` with step > 0 and a <= b, b included within tolerance."""
    parts = text.split(":")
    if len(parts) != 3:
        raise BadInput(f"{where}: a range is START:STOP:STEP, got {text!r}")
    start, stop, step = (_decimal(p, text, where) for p in parts)
    if step <= 0:
        raise BadInput(f"{where}: the step of {text!r} must be positive")
    if stop < start:
        raise BadInput(f"{where}: {text!r} is empty (STOP is below START)")
    count = int(((stop - start) / step + _RANGE_TOL).to_integral_value(rounding=ROUND_FLOOR)) + 1
    if count > MAX_VALUES:
        raise BadInput(f"{where}: {text!r} has more than {MAX_VALUES} values")
    values = [start + i * step for i in range(count)]
    if abs(values[-1] - stop) <= step * _RANGE_TOL:
        values[-1] = stop
    return [decimal_text(v) for v in values]


def integer_range(text: str, where: str) -> list[str]:
    """`a..b`, whole numbers, a <= b."""
    match = _INT_RANGE.match(text.replace(" ", ""))
    if match is None:
        raise BadInput(f"{where}: START..STOP takes whole numbers, got {text!r} (use START:STOP:STEP "
                       "for decimals)")
    start, stop = int(match.group(1)), int(match.group(2))
    if stop < start:
        raise BadInput(f"{where}: {text!r} is empty (STOP is below START)")
    if stop - start + 1 > MAX_VALUES:
        raise BadInput(f"{where}: {text!r} has more than {MAX_VALUES} values")
    return [str(v) for v in range(start, stop + 1)]


def decimal_text(value: Decimal) -> str:
    """Plain notation without trailing zeros: 1.0 -> "1", 0.20 -> "0.2", 1E+1 -> "10"."""
    text = format(value, "f")
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _decimal(part: str, text: str, where: str) -> Decimal:
    try:
        value = Decimal(part.strip())
    except InvalidOperation:
        raise BadInput(f"{where}: {part.strip()!r} in {text!r} is not a number") from None
    if not value.is_finite():
        raise BadInput(f"{where}: {part.strip()!r} in {text!r} is not a finite number")
    return value
