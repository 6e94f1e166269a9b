"""The decision margin follows the link measured before takeoff (`uavmon.fly.link_budget`):
a clean fast link keeps the fixed budget (its flights unchanged), a lossy one gets the resend
waits a write needs all but once in a hundred, within the margin's cap."""

from __future__ import annotations

import math

import pytest

from uavmon.fly.link_budget import WRITE_FRAMES, decision_budget_wall_s, resends_needed
from uavmon.fly.schedule import LATENCY_BUDGET_WALL_S, MAX_MARGIN_FRACTION, plan_timing, shortest_leg_s
from uavmon.sim.scenario_options import ScenarioOptions, build_scenario


def more_than(k: int, p: float, n: int = WRITE_FRAMES) -> float:
    return 1.0 - sum(math.comb(n, j) * p ** j * (1 - p) ** (n - j) for j in range(k + 1))


@pytest.mark.parametrize("loss", [0.001, 0.01, 0.05, 0.1, 0.2, 0.5])
def test_resends_needed_is_the_fewest_that_a_write_exceeds_once_in_a_hundred(loss):
    k = resends_needed(loss)
    assert more_than(k, loss) <= 0.01 and (k == 0 or more_than(k - 1, loss) > 0.01)


def test_a_clean_link_keeps_the_fixed_budget_and_a_lossy_one_waits_its_resends():
    rto = 0.02
    assert decision_budget_wall_s(LATENCY_BUDGET_WALL_S, None, None, rto) == LATENCY_BUDGET_WALL_S
    assert decision_budget_wall_s(LATENCY_BUDGET_WALL_S, 0.0, 0.0005, rto) == LATENCY_BUDGET_WALL_S
    assert decision_budget_wall_s(LATENCY_BUDGET_WALL_S, 0.004, 0.0005, rto) == LATENCY_BUDGET_WALL_S
    # 10 % loss: three losses in a write's six frames are allowed for, 20 + 40 + 80 ms.
    assert decision_budget_wall_s(LATENCY_BUDGET_WALL_S, 0.1, 0.0005, rto) == pytest.approx(0.02 + 0.14)
    # A slow link: its three round trips, if longer than the fixed budget.
    assert decision_budget_wall_s(LATENCY_BUDGET_WALL_S, 0.0, 0.05, rto) == pytest.approx(0.15)


def test_the_margin_grows_with_the_budget_up_to_its_cap():
    scenario = build_scenario(ScenarioOptions(dataset="zebra:animals=20", hours=1.0, area_w_km=10.0,
                                              area_h_km=10.0, rows=4, cols=4))
    clean = plan_timing(scenario, 200.0)
    assert clean.margin_s == 200.0 * LATENCY_BUDGET_WALL_S
    budget = decision_budget_wall_s(LATENCY_BUDGET_WALL_S, 0.1, 0.0005, 0.02)
    lossy = plan_timing(scenario, 200.0, budget_wall_s=budget)
    assert lossy.margin_s == MAX_MARGIN_FRACTION * shortest_leg_s(scenario) > clean.margin_s
    assert plan_timing(scenario, 200.0, 7.0, budget_wall_s=1.0).margin_s == 7.0  # --margin wins
