"""Encounters against a brute-force animals x rounds matrix, on random tracks and paths."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_kit import random_walk_tracks, tracks

from uavmon.sim.encounters import EncounterIndex, count_encounters


def brute_force(path_t, path_x, path_y, trk, samples, radius):
    ax, ay, present = trk.positions_at(samples)
    ux, uy = np.interp(samples, path_t, path_x), np.interp(samples, path_t, path_y)
    near = present & (np.hypot(ax - ux, ay - uy) <= radius)
    starts = near & ~np.concatenate([np.zeros((near.shape[0], 1), bool), near[:, :-1]], axis=1)
    return int(near.sum()), int(starts.sum())


def random_path(rng, hours, side_m, speed_mps=1000 / 60):
    t, x, y = [0.0], [0.0], [0.0]
    while t[-1] < hours * 3600:
        nx, ny = rng.uniform(-side_m / 2, side_m / 2, size=2)
        t.append(t[-1] + np.hypot(nx - x[-1], ny - y[-1]) / speed_mps)
        x.append(nx)
        y.append(ny)
        if rng.random() < 0.3:  # hover a while
            t.append(t[-1] + rng.uniform(0, 300))
            x.append(nx)
            y.append(ny)
    return np.array(t), np.array(x), np.array(y)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), block=st.sampled_from([None, 1, 2, 16, 64]),
       radius=st.sampled_from([50.0, 200.0, 800.0]))
def test_matches_brute_force(seed, block, radius):
    rng = np.random.default_rng(seed)
    side = 3000.0
    trk = random_walk_tracks(rng, n_animals=5, hours=6.0, side_m=side)
    path = random_path(rng, 6.0, side)
    samples = np.arange(1, 6 * 60 + 1) * 60.0
    got = EncounterIndex(trk, samples, block=block).count(*path, radius)
    assert (got.rounds, got.episodes) == brute_force(*path, trk, samples, radius)


def test_edges_single_fix_at_a_sample_and_absence_outside_the_track():
    # Animal 0: one fix exactly at t = 2 min, at the UAV's position then. Animal 1: present
    # from 3 to 5 min only, sitting on the hovering UAV: met at rounds 3, 4, 5.
    trk = tracks([(0, 2.0, 0.0, 0.0), (1, 3.0, 10.0, 0.0), (1, 5.0, 10.0, 0.0)])
    path = (np.array([0.0, 600.0]), np.array([0.0, 0.0]), np.array([0.0, 0.0]))
    samples = np.arange(1, 11) * 60.0
    got = count_encounters(*path, trk, samples, 200.0)
    assert (got.rounds, got.episodes) == (1 + 3, 2)
    # Leaving and coming back makes a second episode.
    trk2 = tracks([(0, 0.0, 0.0, 0.0), (0, 2.0, 0.0, 0.0), (0, 3.0, 900.0, 0.0), (0, 4.0, 0.0, 0.0),
                   (0, 10.0, 0.0, 0.0)])
    got2 = count_encounters(*path, trk2, samples, 200.0)
    assert (got2.rounds, got2.episodes) == (brute_force(*path, trk2, samples, 200.0)) == (9, 2)
