"""Algorithm 1 and eq. 10: ties, ε = 0 and ε = 1, the Q update with known numbers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_kit import CHI2_999, chi_square, visit

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.mdp import MdpPlanner

NORTH, EAST, SOUTH, WEST, STAY = 0, 1, 2, 3, 8


def mdp(epsilon: float, n: int = 3, gamma: float = 0.9, seed: int = 0, rows: int | None = None) -> MdpPlanner:
    grid = Grid(rows or n, n, 1000.0 * n, 1000.0 * (rows or n))
    planner = MdpPlanner(ModelParams(epsilon=epsilon, gamma=gamma, rows=rows or n, cols=n))
    planner.reset(grid, 0, np.random.default_rng(seed))
    return planner


def test_q_update_single_cell_known_numbers():
    # One cell, one action (stay): Q <- R + γ Q, with R = IR sum or R_negative.
    # 20 = 2 events x IR 10; 17 = -1 + 0.9 * 20; 45.3 = 30 + 0.9 * 17.
    p = mdp(epsilon=0.0, n=1, gamma=0.9)
    for n_events, q in ((2, 20.0), (0, 17.0), (3, 45.3)):
        assert p.decide(0, 0.0) == 0
        p.learn(visit(0, 60.0, n_events))
        assert p.q_value(0, STAY) == pytest.approx(q, rel=1e-12)


def test_q_update_uses_max_of_the_next_state():
    # 1x2 grid, γ = 0.5. Cell 0: E -> 1 and stay; cell 1: W -> 0 and stay.
    p = mdp(epsilon=0.0, n=2, rows=1, gamma=0.5)
    first = p.decide(0, 0.0)  # all Q equal: a random action
    p.learn(visit(first, 60.0, 4))  # R = 40, max Q(first) = 0
    a = EAST if first == 1 else STAY
    assert p.q_value(0, a) == 40.0
    # From `first`, Q is all-equal there only if first == 1; use a cell whose Q we know.
    if first == 0:
        assert p.decide(0, 60.0) == 0  # exploits the stay worth 40
        p.learn(visit(0, 120.0, 0))  # R = -1, max Q(0) = 40
        assert p.q_value(0, STAY) == -1 + 0.5 * 40
    else:
        back = p.decide(1, 60.0)  # Q(1) all zero: random
        p.learn(visit(back, 120.0, 0))
        a_back = WEST if back == 0 else STAY
        max_next = 40.0 if back == 0 else 0.0
        assert p.q_value(1, a_back) == -1 + 0.5 * max_next


def test_all_equal_q_is_uniform_over_valid_actions():
    p = mdp(epsilon=0.0, n=3, seed=1)
    targets = [p.decide(4, 0.0) for _ in range(9000)]  # nothing learned: all Q(4, .) = 0
    counts = np.bincount(targets, minlength=9)
    assert chi_square(counts) < CHI2_999[8]


def test_partial_tie_goes_to_the_first_action_in_paper_order():
    p = mdp(epsilon=0.0, n=3, seed=2)
    grid = p.grid
    first = p.decide(4, 0.0)
    p.learn(visit(first, 60.0, 0))  # that action drops to -1; the other eight stay at 0
    tried = next(a for a, t in grid.action_table[4] if t == first)
    expected_action = next(a for a in range(9) if a != tried)
    for _ in range(50):
        assert p.decide(4, 0.0) == grid.target(4, expected_action)


def test_epsilon_zero_always_exploits_after_learning():
    p = mdp(epsilon=0.0, n=3, seed=3)
    best = p.decide(4, 0.0)
    p.learn(visit(best, 60.0, 2))  # Q(4, best) = 20, all others 0
    assert all(p.decide(4, 60.0) == best for _ in range(500))


@pytest.mark.parametrize(("cell", "n_actions"), [(0, 4), (1, 6), (4, 9)])
def test_epsilon_one_is_uniform_over_valid_actions(cell, n_actions):
    p = mdp(epsilon=1.0, n=3, seed=4)
    grid = p.grid
    best = p.decide(cell, 0.0)
    p.learn(visit(best, 60.0, 5))  # a clear maximum that ε = 1 must ignore
    valid = [t for _, t in grid.action_table[cell]]
    draws = [p.decide(cell, 0.0) for _ in range(600 * n_actions)]
    assert set(draws) == set(valid)
    counts = np.array([draws.count(t) for t in valid])
    assert chi_square(counts) < CHI2_999[n_actions - 1]


def test_exploration_rate_matches_epsilon():
    # With a clear maximum, a non-best target can only come from the ε branch:
    # P(non-best) = ε · (k - 1) / k at an inner cell with k = 9 actions.
    p = mdp(epsilon=0.2, n=3, seed=5)
    best = p.decide(4, 0.0)
    p.learn(visit(best, 60.0, 1))
    n = 20000
    others = sum(p.decide(4, 0.0) != best for _ in range(n))
    expected = n * 0.2 * 8 / 9
    assert abs(others - expected) < 4 * np.sqrt(expected)


def test_decisions_made_ahead_are_learned_in_order():
    p = mdp(epsilon=0.0, n=1)
    p.decide(0, 0.0)
    p.decide(0, 60.0)  # a flight loop may queue the next leg before landing
    p.learn(visit(0, 60.0, 1))  # Q = 10
    p.learn(visit(0, 120.0, 0))  # Q = -1 + 0.9 * 10
    assert p.q_value(0, STAY) == pytest.approx(8.0)


def test_handover_without_a_decision_leaves_q_alone_and_a_wrong_cell_is_an_error():
    p = mdp(epsilon=0.0, n=3)
    p.learn(visit(0, 0.0, 3))  # the start cell's handover at t = 0
    assert np.nansum(np.abs(p.q_table())) == 0.0
    target = p.decide(0, 0.0)
    with pytest.raises(ValueError, match="pending decision"):
        p.learn(visit(8 if target != 8 else 7, 60.0, 1))


@settings(max_examples=30, deadline=None)
@given(rows=st.integers(1, 5), cols=st.integers(1, 5), epsilon=st.floats(0, 1), seed=st.integers(0, 10**6))
def test_every_decision_is_a_valid_action(rows, cols, epsilon, seed):
    grid = Grid(rows, cols, 1000.0 * cols, 1000.0 * rows)
    p = MdpPlanner(ModelParams(epsilon=epsilon, rows=rows, cols=cols))
    rng = np.random.default_rng(seed)
    p.reset(grid, 0, rng)
    cell = 0
    for step in range(60):
        target = p.decide(cell, step * 60.0)
        assert target in {t for _, t in grid.action_table[cell]}
        p.learn(visit(target, step * 60.0 + 60.0, int(rng.integers(0, 3))))
        cell = target
    table = p.q_table()
    assert table.shape == (grid.n_cells, 9)
    assert np.isnan(table[0, NORTH]) and not np.isnan(table[0, STAY])
