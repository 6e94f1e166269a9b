"""Hand-made tracks and tiny scenarios shared by the planner and simulator tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.tracks import Tracks
from uavmon.planners.base import Visit
from uavmon.sim.scenario import Scenario, prepare_scenario

REPO_ROOT = Path(__file__).resolve().parents[1]

# Chi-square critical values at p = 0.001 by degrees of freedom: a correct sampler fails a
# fixed-seed test with probability 0.1 %, and then does so deterministically.
CHI2_999 = {1: 10.83, 2: 13.82, 3: 16.27, 4: 18.47, 5: 20.52, 7: 24.32, 8: 26.12, 15: 37.70}


def chi_square(counts: np.ndarray) -> float:
    """Pearson's statistic of observed counts against a uniform distribution."""
    counts = np.asarray(counts, dtype=float)
    expected = counts.sum() / len(counts)
    return float(((counts - expected) ** 2 / expected).sum())


def tracks(fixes: list[tuple[int, float, float, float]], n_animals: int | None = None) -> Tracks:
    """Tracks from (animal, t_minutes, x_m, y_m) rows."""
    a, t, x, y = (np.array(c, dtype=float) for c in zip(*fixes, strict=True))
    n = n_animals or int(a.max()) + 1
    return Tracks(a.astype(np.int32), t * 60.0, x, y, names=[f"animal{i}" for i in range(n)])


def small_params(side_km: float = 2.0, n: int = 2, **changes: float) -> ModelParams:
    """A network of n x n one-round cells by default (1 km cells at 1 km/round)."""
    return ModelParams(area_w_m=side_km * 1000, area_h_m=side_km * 1000, rows=n, cols=n, **changes)


def scenario(fixes: list[tuple[int, float, float, float]], hours: float, **param_changes: float) -> Scenario:
    params = small_params(**param_changes)
    return prepare_scenario(tracks(fixes), params, hours)


def row_of_three(fixes: list[tuple[int, float, float, float]], hours: float, **changes: float) -> Scenario:
    """Three 1-km cells in a row (centres at x = −1000, 0, 1000): legs of 1 round, 2 end to end."""
    params = ModelParams(area_w_m=3000.0, area_h_m=1000.0, rows=1, cols=3, **changes)
    return prepare_scenario(tracks(fixes), params, hours)


TINY_CENTRES = [(-500.0, 500.0), (500.0, 500.0), (-500.0, -500.0), (500.0, -500.0)]


def tiny_world(rows: list[tuple[int, int, int]], rounds: int) -> Scenario:
    """2 x 2 cells of 1 km (legs of 1 round, 2 across the diagonal): rows are (animal, minute,
    cell) fixes, one per animal and minute; small enough to try every flight."""
    fixes = sorted({(a, float(t), *TINY_CENTRES[c]) for a, t, c in rows})
    fixes = list({(a, t): (a, t, x, y) for a, t, x, y in fixes}.values())
    return prepare_scenario(tracks(fixes), small_params(dt_stay_s=120.0), rounds / 60)


def visit(cell: int, t_s: float, n_events: int, ir: float = 10.0) -> Visit:
    return Visit(cell, t_s, np.full(n_events, max(t_s - 60.0, 0.0)), np.full(n_events, ir))


def random_walk_tracks(rng: np.random.Generator, n_animals: int, hours: float, side_m: float,
                       fix_min: float = 10.0, step_m: float = 300.0) -> Tracks:
    """Animals wandering inside a side_m square, with some gaps and jittered fix times."""
    rows = []
    for a in range(n_animals):
        t0 = rng.uniform(0, 60)
        times = np.arange(t0, hours * 60, fix_min)
        times = times + rng.uniform(-2, 2, size=len(times))
        times = np.sort(times[rng.random(len(times)) > 0.15])
        pos = rng.uniform(-side_m / 2, side_m / 2, size=2)
        for t in times:
            pos = np.clip(pos + rng.normal(0, step_m, size=2), -side_m / 2, side_m / 2)
            rows.append((a, float(t), float(pos[0]), float(pos[1])))
    return tracks(rows, n_animals)


def walking_world(seed: int, n: int, hours: float, animals: int, dt_stay_s: float) -> Scenario:
    """n x n cells of 2 km with `animals` random walkers (steps of 700 m): the property tests' world."""
    params = small_params(side_km=2.0 * n, n=n, dt_stay_s=dt_stay_s)
    walks = random_walk_tracks(np.random.default_rng(seed), n_animals=animals, hours=hours,
                               side_m=2000.0 * n, step_m=700.0)
    return prepare_scenario(walks, params, hours)


def grid_of(params: ModelParams) -> Grid:
    return Grid(params.rows, params.cols, params.area_w_m, params.area_h_m)


def wandering_world(seed: int, n_animals: int, hours: float = 12.0) -> Scenario:
    """3 x 3 cells of 2 km (legs of 2-3 rounds), random walkers, an event every 20 min of a stay:
    the references' small world."""
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    tracks = random_walk_tracks(np.random.default_rng(seed), n_animals=n_animals, hours=hours, side_m=6000.0)
    return prepare_scenario(tracks, params, hours=hours)
