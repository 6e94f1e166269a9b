"""Options every command that reads or writes mission files shares: the safety limits and
the home position a format may need."""

from __future__ import annotations

import argparse
import math

from uavmon.errors import BadInput
from uavmon.mission.limits import DEFAULT_ALT_LIMIT_M, DEFAULT_MAX_ITEMS, Limits


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("safety limits")
    g.add_argument("--alt-limit", default=str(DEFAULT_ALT_LIMIT_M), metavar="M",
                   help="highest altitude above home (or terrain) allowed, metres (default: %(default)s)")
    g.add_argument("--max-items", default=str(DEFAULT_MAX_ITEMS), metavar="N",
                   help="most mission items allowed, home excluded (default: %(default)s, ArduPilot's 650 "
                        "minus home)")


def limits_from(args: argparse.Namespace) -> Limits:
    try:
        alt_limit = float(args.alt_limit)
    except ValueError:
        raise BadInput(f"--alt-limit: expected metres, got {args.alt_limit!r}") from None
    try:
        max_items = int(args.max_items)
    except ValueError:
        raise BadInput(f"--max-items: expected a whole number, got {args.max_items!r}") from None
    return Limits(alt_limit_m=alt_limit, max_items=max_items)


def parse_metres(option: str, text: str | None) -> float | None:
    """An optional finite number (metres, seconds) such as --home-alt; None stays None."""
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise BadInput(f"{option}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise BadInput(f"{option}: expected a finite number, got {text!r}")
    return value
