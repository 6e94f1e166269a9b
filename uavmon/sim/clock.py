"""The simulation clock: t = 0 at the start, whole rounds of `round_s` up to the horizon."""

from __future__ import annotations

import math

import numpy as np

HOUR_S = 3600.0


def whole_rounds(horizon_s: float, round_s: float) -> int:
    """Rounds that end at or before the horizon (a hair of float slack at the boundary)."""
    return math.floor(horizon_s / round_s + 1e-9)


def round_samples(horizon_s: float, round_s: float) -> np.ndarray:
    """The encounter check's instants: the end of every whole round, k·round for k = 1..N."""
    return np.arange(1, whole_rounds(horizon_s, round_s) + 1, dtype=np.float64) * round_s


def hours_spanned(horizon_s: float) -> int:
    """Hourly bins of the VoI curve: ceil(horizon / 1 h), at least one."""
    return max(1, math.ceil(horizon_s / HOUR_S - 1e-9))
