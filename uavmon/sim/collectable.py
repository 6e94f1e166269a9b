"""The events as the references see them: grouped by cell and by the first round that can collect them.

A handover at the end of round T (instant T·round) takes every buffered event with t ≤ T·round
(`sim.heads`). So an event at t can first be collected at round r = the smallest T with
T·round ≥ t, and its VoI when collected at round T ≥ r is its worth at r times d^(T − r), with
d = e^(−B·round) the decay of one round. Events of one cell with the same r are one group: any
flight collects them together. The exact optimum (`sim.optimum`) and the relaxation bound
(`sim.relaxation`) both count VoI this way, which is the simulator's own accounting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavmon.sim.scenario import Scenario


@dataclass(frozen=True)
class EventGroups:
    """Per group: its cell, its first collectable round and its VoI if collected then."""

    cell: np.ndarray  # int64
    first_round: np.ndarray  # int64, 0..n_rounds
    worth: np.ndarray  # float64
    decay: float  # d: the factor one round of waiting multiplies a VoI by
    n_rounds: int

    def __len__(self) -> int:
        return len(self.cell)


def first_rounds(t_s: np.ndarray, round_s: float) -> np.ndarray:
    """The smallest round T ≥ 0 with T·round ≥ t, computed as the simulator compares (floats)."""
    r = np.maximum(np.ceil(t_s / round_s), 0.0).astype(np.int64)
    r -= (r > 0) & ((r - 1) * round_s >= t_s)
    r += r * round_s < t_s
    return r


def event_groups(scenario: Scenario) -> EventGroups:
    """The groups of the events that a handover by the horizon can collect."""
    params, ev = scenario.params, scenario.events
    round_s, n_rounds = params.round_s, scenario.n_rounds
    b_per_s = params.voi_b_per_min / 60.0
    r = first_rounds(ev.t_s, round_s)
    keep = r <= n_rounds
    r, cell, t, ir = r[keep], ev.cell[keep].astype(np.int64), ev.t_s[keep], ev.ir[keep]
    worth = ir * np.exp(-b_per_s * (r * round_s - t))
    key = cell * (n_rounds + 1) + r
    uniq, inverse = np.unique(key, return_inverse=True)
    summed = np.bincount(inverse, weights=worth, minlength=len(uniq))
    return EventGroups(uniq // (n_rounds + 1), uniq % (n_rounds + 1), summed,
                       math.exp(-b_per_s * round_s), n_rounds)
