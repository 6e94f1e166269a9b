"""Movement statistics of tracks in real metres: what makes synthetic data comparable to real.

Steps are measured in a local ENU frame centred on the dataset (no scaling into a network),
between consecutive fixes of one animal, whatever the interval. "Within 1 km an hour
before" is the share of fixes lying within 1 km of where the same animal was one hour
earlier (its position then interpolated between fixes; fixes less than an hour after the
animal's first fix are left out): high for animals that linger, low for ones on the move.
The median of that one-hour displacement compares animals tracked at different intervals.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from uavmon.traces.projection import local_metres
from uavmon.traces.raw import RawTracks

LOOKBACK_S = 3600.0
NEAR_M = 1000.0


@dataclass(frozen=True)
class StepStats:
    """Step and revisit statistics of one animal or of a whole dataset."""

    fixes: int
    median_interval_min: float
    step_median_m: float
    step_p90_m: float
    within_1km_1h_share: float  # NaN when no fix has track an hour before it
    displacement_1h_median_m: float  # median distance from the position an hour earlier


@dataclass(frozen=True)
class AnimalSummary:
    """What `uavmon tracks` lists per animal."""

    name: str
    first_s: float  # Unix seconds
    last_s: float
    bbox_ew_km: float
    bbox_ns_km: float
    steps: StepStats

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def step_stats(raw: RawTracks, east: np.ndarray | None = None, north: np.ndarray | None = None,
               animals: np.ndarray | None = None) -> StepStats:
    """Statistics over the given animals (all by default) of `raw`."""
    if east is None or north is None:
        east, north = local_metres(raw)
    bounds = raw.animal_bounds()
    chosen = np.arange(raw.n_animals) if animals is None else np.asarray(animals)
    intervals, steps, displacements = [], [], []
    for a in chosen:
        lo, hi = int(bounds[a]), int(bounds[a + 1])
        t, x, y = raw.time_s[lo:hi], east[lo:hi], north[lo:hi]
        intervals.append(np.diff(t))
        steps.append(np.hypot(np.diff(x), np.diff(y)))
        if len(t) == 0:
            continue
        earlier = t - LOOKBACK_S
        has_track = earlier >= t[0]
        dx = x[has_track] - np.interp(earlier[has_track], t, x)
        dy = y[has_track] - np.interp(earlier[has_track], t, y)
        displacements.append(np.hypot(dx, dy))
    all_intervals = np.concatenate(intervals) if intervals else np.zeros(0)
    all_steps = np.concatenate(steps) if steps else np.zeros(0)
    moved = np.concatenate(displacements) if displacements else np.zeros(0)
    fixes = int(sum(int(bounds[a + 1] - bounds[a]) for a in chosen))
    return StepStats(
        fixes=fixes,
        median_interval_min=_quantile(all_intervals, 0.5) / 60.0,
        step_median_m=_quantile(all_steps, 0.5),
        step_p90_m=_quantile(all_steps, 0.9),
        within_1km_1h_share=float(np.mean(moved <= NEAR_M)) if len(moved) else float("nan"),
        displacement_1h_median_m=_quantile(moved, 0.5),
    )


def animal_summaries(raw: RawTracks) -> list[AnimalSummary]:
    """One summary per animal, in the order of `raw.names`."""
    east, north = local_metres(raw)
    bounds = raw.animal_bounds()
    summaries = []
    for a, name in enumerate(raw.names):
        lo, hi = int(bounds[a]), int(bounds[a + 1])
        if hi == lo:
            continue
        x, y = east[lo:hi], north[lo:hi]
        summaries.append(AnimalSummary(
            name=name, first_s=float(raw.time_s[lo]), last_s=float(raw.time_s[hi - 1]),
            bbox_ew_km=float(x.max() - x.min()) / 1000.0, bbox_ns_km=float(y.max() - y.min()) / 1000.0,
            steps=step_stats(raw, east, north, np.array([a]))))
    return summaries


def _quantile(values: np.ndarray, q: float) -> float:
    return float(np.quantile(values, q)) if len(values) else float("nan")
