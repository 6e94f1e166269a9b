"""What a bad radio does to each packet: loss, duplication, delay with jitter, reordering.

Pure and seeded, so a test can replay it: a `FaultModel` draws the same five random numbers
for every packet, whatever happens to it, so the k-th packet of a direction meets the same
fate for the same seed however the others fared (and however long the run lasts).

Faults are written the way `tc netem` users think of them, as `loss=0.1,duplicate=0.01,
reorder=0.02,delay=20ms,jitter=5ms,hold=30ms` (rates are fractions or percentages; times
take `ms` or `s`, plain numbers are milliseconds). A reordered packet is held back by `hold`
on top of its delay so the packets after it overtake it.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, fields, replace

from uavmon.errors import BadInput

MAX_DELAY_S = 10.0
DEFAULT_HOLD_S = 0.03


@dataclass(frozen=True)
class Faults:
    """Fault rates (0..1) and times (seconds) of one direction of a link."""

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay: float = 0.0
    jitter: float = 0.0
    hold: float = DEFAULT_HOLD_S

    def describe(self) -> str:
        parts = [f"{name} {100 * getattr(self, name):g} %" for name in ("loss", "duplicate", "reorder")
                 if getattr(self, name)]
        parts += [f"{name} {1000 * getattr(self, name):g} ms" for name in ("delay", "jitter")
                  if getattr(self, name)]
        return ", ".join(parts) or "clean"


RATES = ("loss", "duplicate", "reorder")
TIMES = ("delay", "jitter", "hold")


def parse_rate(text: str, option: str) -> float:
    """`0.1`, `10%` -> 0.1; a fraction in [0, 1]."""
    raw = text.strip()
    percent = raw.endswith("%")
    try:
        value = float(raw[:-1] if percent else raw)
    except ValueError:
        raise BadInput(f"{option}: expected a rate such as 0.1 or 10%, got {text!r}") from None
    if percent:
        value /= 100.0
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise BadInput(f"{option}: a rate must be within 0..1 (0..100%), got {text!r}")
    return value


def parse_duration(text: str, option: str) -> float:
    """`20ms`, `0.02s`, `20` (milliseconds) -> seconds, within 0..10 s."""
    raw = text.strip().lower()
    scale = 1e-3
    if raw.endswith("ms"):
        raw = raw[:-2]
    elif raw.endswith("s"):
        raw, scale = raw[:-1], 1.0
    try:
        value = float(raw) * scale
    except ValueError:
        raise BadInput(f"{option}: expected a time such as 20ms or 0.02s, got {text!r}") from None
    if not (math.isfinite(value) and 0.0 <= value <= MAX_DELAY_S):
        raise BadInput(f"{option}: a time must be within 0..{MAX_DELAY_S:g} s, got {text!r}")
    return value


def parse_faults(spec: str, option: str = "--faults", base: Faults | None = None) -> Faults:
    """`loss=0.1,delay=20ms,...` on top of `base` (default: a clean link)."""
    faults = base or Faults()
    names = {f.name for f in fields(Faults)}
    for part in (p.strip() for p in spec.split(",")):
        if not part:
            continue
        name, sep, value = part.partition("=")
        name = name.strip()
        if not sep or name not in names:
            raise BadInput(f"{option}: expected NAME=VALUE with NAME one of {', '.join(RATES + TIMES)}, "
                           f"got {part!r}")
        option_name = f"{option} {name}"
        parsed = parse_rate(value, option_name) if name in RATES else parse_duration(value, option_name)
        faults = replace(faults, **{name: parsed})
    return faults


@dataclass(frozen=True)
class Fate:
    """What happens to one packet: the delays of the copies sent (none: dropped)."""

    delays: tuple[float, ...]
    reordered: bool = False

    @property
    def dropped(self) -> bool:
        return not self.delays


class FaultModel:
    """The seeded fate of each successive packet of one direction."""

    def __init__(self, faults: Faults, seed: int, stream: int) -> None:
        self.faults = faults
        self._rng = random.Random((int(seed) << 8) | (stream & 0xFF))

    def fate(self) -> Fate:
        draw = self._rng.random
        u_loss, u_dup, u_reorder, u_jitter, u_jitter_dup = draw(), draw(), draw(), draw(), draw()
        f = self.faults
        if u_loss < f.loss:
            return Fate(())
        reordered = u_reorder < f.reorder
        first = self._delay(u_jitter) + (f.hold if reordered else 0.0)
        if u_dup < f.duplicate:
            return Fate((first, self._delay(u_jitter_dup)), reordered)
        return Fate((first,), reordered)

    def _delay(self, u: float) -> float:
        f = self.faults
        return max(0.0, f.delay + (2.0 * u - 1.0) * f.jitter)
