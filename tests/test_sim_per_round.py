"""The fast engine + vectorised metrics give exactly what the plain per-round loop gives."""

import numpy as np
import pytest
from sim_kit import random_walk_tracks, small_params

from uavmon.planners import make_planner
from uavmon.sim.batch import run_once, run_seed
from uavmon.sim.per_round import fly_per_round
from uavmon.sim.scenario import prepare_scenario


@pytest.mark.parametrize("planner", ["mdp", "greedy", "tsp", "random", "freshness"])
@pytest.mark.parametrize(("seed", "side_km", "n"), [(1, 6.0, 3), (2, 9.0, 3), (3, 4.0, 4)])
def test_engine_matches_per_round_reference(planner, seed, side_km, n):
    # Cells of 1-2.25 km at 1 km/round: legs of 1-4 rounds, diagonals that end mid-round,
    # and animals close enough to the UAV to be met often.
    rng = np.random.default_rng(seed)
    params = small_params(side_km=side_km, n=n, dt_stay_s=1800.0)
    tracks = random_walk_tracks(rng, n_animals=4, hours=12.0, side_m=side_km * 1000)
    sc = prepare_scenario(tracks, params, hours=12.0)
    ref = fly_per_round(sc, make_planner(planner, params), run_seed(seed, 0))
    fast = run_once(sc, planner, seed, 0)
    assert fast.visits == len(ref.visits)
    assert fast.events_collected == ref.events_collected > 0
    assert fast.voi_total == pytest.approx(ref.voi_total, rel=1e-12)
    assert sorted(fast.delays_min.tolist()) == pytest.approx(sorted(ref.delays_min), abs=1e-9)
    assert (fast.encounters, fast.encounter_episodes) == (ref.encounters, ref.encounter_episodes)
    assert ref.encounters > 0
