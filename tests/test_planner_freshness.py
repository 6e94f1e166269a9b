"""`freshness` on hand-made visits: its rate estimates, buffer values, plans and final sweep.

Grids here are rows of cells 1 km apart at 1 km/round, so a leg of k cells takes k rounds
(60 s each) and the numbers can be worked out by hand.
"""

import math

import numpy as np
import pytest
from sim_kit import random_walk_tracks, small_params

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.travel import leg_rounds
from uavmon.planners import make_planner
from uavmon.planners.base import Visit, tell_mission_end
from uavmon.planners.final_sweep import FinalSweep, _SwapCosts, left_behind, route_seconds, sweep_route
from uavmon.planners.freshness import FreshnessPlanner, FreshnessSettings
from uavmon.planners.lookahead import STOP, Lookahead, plan_patterns
from uavmon.planners.rates import CellRates, ExpectedBuffers
from uavmon.sim.batch import run_seed
from uavmon.sim.engine import fly
from uavmon.sim.scenario import prepare_scenario

HOUR = 3600.0
B_PER_S = 0.02 / 60.0


def events_visit(cell: int, at_s: float, times_s: list[float], ir: float = 10.0) -> Visit:
    return Visit(cell, at_s, np.array(times_s, dtype=float), np.full(len(times_s), ir))


def rates(n: int = 3, **changes: float) -> CellRates:
    kw = {"prior_rate_per_s": 1 / HOUR, "prior_ir": 10.0, "prior_exposure_s": 4 * HOUR,
          "recent_tau_s": 6 * HOUR, "recent_prior_s": 2 * HOUR} | changes
    return CellRates(n, **kw)


def row_grid(n: int) -> Grid:
    return Grid(1, n, n * 1000.0, 1000.0)


# -- rates -----------------------------------------------------------------------------------
def test_an_unseen_cell_keeps_the_optimistic_prior():
    r = rates()
    events, ir = r.rates(10 * HOUR)
    assert events == pytest.approx(np.full(3, 1 / HOUR))
    assert ir == pytest.approx(np.full(3, 10 / HOUR))


def test_a_cell_seen_busy_is_estimated_at_its_rate_and_an_empty_one_fades():
    r = rates()
    for h in range(1, 49):  # cell 0: 3 events an hour for two days; cell 1: visited, always empty
        r.observe(events_visit(0, h * HOUR, [h * HOUR - 50 * 60, h * HOUR - 30 * 60, h * HOUR - 10 * 60]))
        r.observe(events_visit(1, h * HOUR, []))
    events, _ = r.rates(48 * HOUR)
    assert events[0] * HOUR == pytest.approx(3.0, rel=0.05)
    assert events[1] * HOUR < 0.05
    assert events[2] * HOUR == pytest.approx(1.0)  # never seen
    long_run, _ = r.long_run_rates()
    assert long_run[1] * HOUR == pytest.approx(4 / 52)  # 4 prior events over 4 h + 48 h empty


def test_a_stale_estimate_returns_to_the_cells_long_run_rate():
    r = rates(recent_tau_s=2 * HOUR)
    r.observe(events_visit(0, 10 * HOUR, []))  # 10 h empty
    r.observe(events_visit(0, 12 * HOUR, [11 * HOUR + 60 * k for k in range(20)]))  # a burst
    burst, _ = r.rates(12 * HOUR)
    later, _ = r.rates(60 * HOUR)
    long_run, _ = r.long_run_rates()
    assert burst[0] > 2 * long_run[0]
    assert later[0] == pytest.approx(long_run[0], rel=1e-6)


def test_expected_waiting_is_rate_times_wait_and_visits_cannot_go_back_in_time():
    r = rates()
    r.observe(events_visit(2, 5 * HOUR, []))
    waiting = r.expected_waiting(5 * HOUR)
    assert waiting[2] == 0.0 and waiting[0] == pytest.approx(5.0)  # prior 1/h since t = 0
    with pytest.raises(ValueError):
        r.observe(events_visit(2, 4 * HOUR, []))


def test_expected_buffers_hold_decayed_arrivals_plus_the_late_floor():
    rho = np.array([10 / HOUR, 0.0])
    plain = ExpectedBuffers(rho, B_PER_S, 60.0)
    tau = np.array([30 * 60.0, 30 * 60.0])
    held = plain.held(np.array([0, 1]), np.zeros(2), tau)
    assert held[0] == pytest.approx(10 / HOUR * (1 - math.exp(-B_PER_S * 1800)) / B_PER_S)
    assert held[1] == 0.0
    floored = ExpectedBuffers(rho, B_PER_S, 60.0, late_worth=0.1)
    assert floored.held(np.array([0]), np.zeros(1), tau[:1])[0] == pytest.approx(0.9 * held[0] + 0.1 * 5.0)
    hover = plain.hovered(np.array([0]), np.zeros(1), np.array([HOUR]))[0]
    assert hover == pytest.approx(10 * (1 - math.exp(-B_PER_S * 60)) / (B_PER_S * 60))


# -- lookahead -------------------------------------------------------------------------------
def test_plan_patterns_cover_every_short_plan_once():
    pats = plan_patterns(2, 2)
    rows = {tuple(r) for r in pats.tolist()}
    assert len(rows) == len(pats)
    assert rows == {(a, b) for a in range(3) for b in (*range(3), STOP) if a != b}


def lookahead_on_row(n: int, **kw: float) -> Lookahead:
    legs = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :]).astype(float) * 60.0
    np.fill_diagonal(legs, 60.0)
    return Lookahead(legs, depth=kw.get("depth", 3), breadth=kw.get("breadth", n - 1),
                     window_s=kw.get("window_s", 40 * 60.0), residual_weight=kw.get("residual_weight", 0.5))


def square_legs(n: int = 3) -> np.ndarray:
    """Legs in seconds on an n x n grid of 1 km cells: side 1 round, diagonal 2, corner to corner 3."""
    params = small_params(side_km=float(n), n=n)
    return leg_rounds(Grid(n, n, n * 1000.0, n * 1000.0), params).astype(float) * 60.0


def test_it_flies_past_its_neighbours_to_the_cell_that_holds_most():
    look = Lookahead(square_legs(), depth=3, breadth=8, window_s=40 * 60.0, residual_weight=0.5)
    rho = np.zeros(9)
    rho[8] = 50 / HOUR  # the far corner is busy; going by a neighbour would cost a round
    step, margin = look.best_step(0, HOUR, np.zeros(9), ExpectedBuffers(rho, B_PER_S, 60.0))
    assert step == 8 and margin > 0


def test_it_hovers_where_the_events_are_when_the_rest_is_empty():
    look = lookahead_on_row(4)
    rho = np.array([0, 0, 6.0, 0]) / HOUR * 10
    last = np.array([0, 0, HOUR, 0])  # just collected cell 2
    step, _ = look.best_step(2, HOUR, last, ExpectedBuffers(rho, B_PER_S, 60.0))
    assert step == 2


def test_it_shuttles_between_two_busy_cells():
    look = lookahead_on_row(3)
    rho = np.array([6.0, 0.0, 6.0]) / HOUR * 10
    last = np.array([0.0, 0.0, HOUR])  # at cell 2 now, cell 0 not emptied for an hour
    step, _ = look.best_step(2, HOUR, last, ExpectedBuffers(rho, B_PER_S, 60.0))
    assert step == 0


def test_the_plan_score_is_what_the_model_says_the_plan_collects():
    look = lookahead_on_row(3, depth=2, window_s=10 * 60.0, residual_weight=0.0)
    rho = np.array([1.0, 2.0, 3.0]) / HOUR
    model = ExpectedBuffers(rho, B_PER_S, 60.0)
    plans, score = look.plan(0, 0.0, np.zeros(3), model)
    row = int(np.flatnonzero((plans[:, 0] == 2) & (plans[:, 1] == 1))[0])
    # Fly 0 -> 2 (2 rounds), 2 -> 1 (1 round), hover at 1 for the 7 rounds left.
    want = (model.held(np.array([2]), np.zeros(1), np.array([120.0]))[0]
            + model.held(np.array([1]), np.zeros(1), np.array([180.0]))[0]
            + model.hovered(np.array([1]), np.array([180.0]), np.array([600.0]))[0])
    assert score[row] == pytest.approx(want)


# -- the final sweep -------------------------------------------------------------------------
def test_left_behind_counts_arrivals_after_each_visit():
    legs = np.array([[60.0, 600.0, 1200.0], [600.0, 60.0, 600.0], [1200.0, 600.0, 60.0]])
    w = np.array([1.0, 2.0, 4.0]) / HOUR
    # Route 0, 1, 2: cell 0 waits 20 min to the end, cell 1 10 min, cell 2 none.
    assert left_behind([0, 1, 2], w, legs) == pytest.approx((1 * 20 + 2 * 10) / 60)
    assert route_seconds(0, [1, 2], legs) == 1200.0


def test_a_neighbour_swap_changes_what_is_left_behind_by_what_the_sweep_reckons():
    rng = np.random.default_rng(5)
    for _ in range(50):
        points = rng.random((12, 2)) * 10
        legs = 60.0 + 60.0 * np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
        rates = rng.random(12) / HOUR
        route = rng.permutation(12)[:int(rng.integers(2, 12))].tolist()
        swaps, before = _SwapCosts(route, rates.tolist(), legs.tolist()), left_behind(route, rates, legs)
        for i in range(len(route) - 1):
            swapped = [*route[:i], route[i + 1], route[i], *route[i + 2:]]
            assert swaps.change(i) == pytest.approx(left_behind(swapped, rates, legs) - before, abs=1e-12)


def test_the_sweep_goes_busiest_last_and_quiet_cells_first_on_a_short_path():
    legs = lookahead_on_row(8).legs_s
    w = np.array([0.0, 0.01, 0.01, 0.01, 3.0, 0.01, 0.01, 2.0]) / HOUR
    route = sweep_route([1, 2, 3, 4, 5, 6, 7], w, legs, start=0, busy_share=0.9)
    assert route[-1] == 4 and route[-2] == 7
    assert route[:5] == [1, 2, 3, 5, 6]  # the quiet ones, nearest first from cell 0
    assert sorted(route) == [1, 2, 3, 4, 5, 6, 7]


def test_final_sweep_lets_the_planner_choose_until_the_route_must_start():
    legs = lookahead_on_row(5).legs_s
    w = np.array([0.0, 1.0, 2.0, 3.0, 4.0]) / HOUR  # busiest last: the route is 1, 2, 3, 4

    def targets(now_s):
        return np.array([1, 2, 3, 4]), w, np.ones(5)

    sweep = FinalSweep(legs, end_s=600.0, replan_s=600.0)
    assert sweep.override(0, 0.0, 0, targets) is None
    assert sweep.override(0, 300.0, 0, targets) is None  # hover to 360 s, then 4 rounds: 600 s
    assert sweep.override(0, 360.0, 0, targets) == 1 and sweep.started
    assert sweep.route == [1, 2, 3, 4]
    assert sweep.override(1, 420.0, 1, targets) == 2  # once started, it is followed


def test_a_route_too_long_leaves_out_the_cells_expected_to_hold_least():
    legs = square_legs()
    waiting = np.array([0, 3.0, 5.0, 0.4, 0.1, 2.0, 5.0, 0.2, 4.0])
    targets_cells = np.arange(1, 9)

    def targets(now_s):
        return targets_cells, np.full(9, 1 / HOUR), waiting

    route = FinalSweep(legs, end_s=6 * 60.0, replan_s=600.0)._fitting(0, 0.0, targets)
    assert route and route_seconds(0, route, legs) <= 6 * 60.0
    dropped = set(targets_cells.tolist()) - set(route)
    assert dropped and max(waiting[list(dropped)]) <= min(waiting[route])


# -- the planner -----------------------------------------------------------------------------
def freshness(n: int = 5, **settings) -> FreshnessPlanner:
    p = FreshnessPlanner(ModelParams(area_w_m=n * 1000.0, area_h_m=1000.0, rows=1, cols=n),
                         FreshnessSettings(**settings))
    p.reset(row_grid(n), 0, np.random.default_rng(0))
    return p


def test_it_returns_to_where_it_has_seen_events():
    p = FreshnessPlanner(small_params(side_km=3.0, n=3), FreshnessSettings())
    p.reset(Grid(3, 3, 3000.0, 3000.0), 0, np.random.default_rng(0))
    t = 0.0
    for _ in range(40):  # half-hourly visits everywhere: only the far corner (cell 8) has events
        t += 30 * 60.0
        for cell in range(9):
            p.learn(events_visit(cell, t + cell, [t - 600.0, t - 300.0] if cell == 8 else []))
    assert p.decide(0, t + 60.0) == 8


def test_the_same_visits_give_the_same_decisions_whatever_the_generator():
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    tracks = random_walk_tracks(np.random.default_rng(5), n_animals=4, hours=8.0, side_m=6000.0)
    sc = prepare_scenario(tracks, params, hours=8.0)
    a = fly(sc, make_planner("freshness", params), run_seed(0, 0))
    b = fly(sc, make_planner("freshness", params), run_seed(7, 3))
    assert [v.cell for v in a.visits] == [v.cell for v in b.visits]
    assert [v.arrival_s for v in a.visits] == [v.arrival_s for v in b.visits]


def test_it_sweeps_before_the_mission_ends():
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    tracks = random_walk_tracks(np.random.default_rng(8), n_animals=4, hours=12.0, side_m=6000.0)
    sc = prepare_scenario(tracks, params, hours=12.0)
    with_sweep = fly(sc, make_planner("freshness", params), run_seed(0, 0))
    planner = FreshnessPlanner(params, FreshnessSettings(sweep=False))
    without = fly(sc, planner, run_seed(0, 0))

    def left(log):
        last = {}
        for v in log.visits:
            last[v.cell] = v.arrival_s
        ev = sc.events
        return sum(int(t > last.get(int(c), -1.0)) for t, c in zip(ev.t_s, ev.cell, strict=True))

    assert left(with_sweep) <= left(without)
    assert left(with_sweep) <= 0.02 * len(sc.events)


def test_without_a_mission_end_it_plans_as_usual():
    p = freshness(3)
    tell_mission_end(make_planner("mdp", ModelParams()), 100.0)  # planners that do not ask ignore it
    p.learn(events_visit(0, 0.0, []))
    assert p.decide(0, 60.0) in range(3) and p._sweep is None


def test_a_sweep_that_would_gather_too_little_is_not_flown():
    legs = square_legs()
    waiting = np.array([0, 3.0, 5.0, 0.4, 0.1, 2.0, 5.0, 0.2, 4.0])

    def targets(now_s):
        return np.arange(1, 9), np.full(9, 1 / HOUR), waiting

    capped = FinalSweep(legs, end_s=HOUR, replan_s=600.0, longest_s=6 * 60.0)._fitting(0, 0.0, targets)
    assert capped and route_seconds(0, capped, legs) <= 6 * 60.0  # the mission has an hour; the cap wins
    picky = FinalSweep(legs, end_s=HOUR, replan_s=600.0, longest_s=6 * 60.0, min_cover=0.99)
    assert picky._fitting(0, 0.0, targets) == []
    assert picky.override(0, 0.0, 0, targets) is None and not picky.started
