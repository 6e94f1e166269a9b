"""Option value parsers: text as typed in, a value or one `BadInput` line naming option and value.

Every command (and a sweep's cells) checks its numbers with these, so the same value is
refused the same way wherever it is typed.
"""

from __future__ import annotations

import math

from uavmon.errors import BadInput


def _number(option: str, text: str) -> float:
    try:
        value = float(str(text).strip())
    except ValueError:
        raise BadInput(f"{option}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise BadInput(f"{option}: expected a finite number, got {text!r}")
    return value


def positive_float(option: str, text: str) -> float:
    value = _number(option, text)
    if value <= 0:
        raise BadInput(f"{option}: must be positive, got {text!r}")
    return value


def unit_float(option: str, text: str) -> float:
    value = _number(option, text)
    if not 0.0 <= value <= 1.0:
        raise BadInput(f"{option}: must be within [0, 1], got {text!r}")
    return value


def positive_int(option: str, text: str, maximum: int = 1_000_000) -> int:
    try:
        value = int(str(text).strip())
    except ValueError:
        raise BadInput(f"{option}: expected a whole number, got {text!r}") from None
    if not 1 <= value <= maximum:
        raise BadInput(f"{option}: must be within 1..{maximum}, got {text!r}")
    return value


def seed_value(text: str) -> int:
    try:
        value = int(str(text).strip())
    except ValueError:
        raise BadInput(f"--seed: expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise BadInput(f"--seed: must not be negative, got {text!r}")
    return value
