"""The flight loop's battery ledger: it returns, lands and takes off at the simulator's rounds,
prices a reported path as the mock's pack draws it, and lets the vehicle's report call a
return early only when the vehicle drew more than its profile, or its charge would leave less
than half the reserve at home."""

from __future__ import annotations

import numpy as np
import pytest

from tests.test_vehicle_endurance import _scenario
from uavmon.fly.battery import BatteryReport, FlightBattery, path_energy_wh
from uavmon.model.vehicle import FIXED_WING, MULTIROTOR, VehicleProfile
from uavmon.planners import make_planner
from uavmon.sim.batch import run_seed
from uavmon.sim.endurance import HOME_CELL, fly_vehicle
from uavmon.sim.heads import ClusterHeads

SHORT = VehicleProfile("short", MULTIROTOR, 10.0, 100.0, 6000.0 / 20, 6000.0 / 18, 0.2, 15.0)
SHORT_WING = VehicleProfile("short-wing", FIXED_WING, 16.8, 100.0, 6000.0 / 20, 6000.0 / 18, 0.2, 15.0,
                            40.0, 25.0)


def loop_ledger(sc, planner_name: str, profile: VehicleProfile) -> tuple[FlightBattery, list]:
    """Drive the ledger as `FlightLoop` does (decide, return if it must, resume the leg):
    the visits it makes, (cell, round end)."""
    planner = make_planner(planner_name, sc.params)
    planner.reset(sc.grid, HOME_CELL, run_seed(0, 0))
    battery = FlightBattery(profile, sc)
    heads_visits = [(HOME_CELL, 0.0)]
    cell, k, round_s = HOME_CELL, 0, sc.params.round_s
    heads = ClusterHeads(sc)
    planner.learn(heads.handover(HOME_CELL, 0.0))
    while True:
        target = planner.decide(cell, k * round_s)
        if battery.must_return(cell, target, None, None):
            planned = battery.fly_home(cell, k)
            if planned.landed_s > sc.horizon_s:
                break
            heads.handover(HOME_CELL, planned.landed_s)
            heads_visits.append((HOME_CELL, planned.landed_s))
            if planned.takeoff_round is None:
                break
            cell, k = HOME_CELL, planned.takeoff_round
            heads.handover(HOME_CELL, k * round_s)
            heads_visits.append((HOME_CELL, k * round_s))
        k += battery.fly_leg(cell, target)
        if k > sc.n_rounds:
            break
        cell = target
        planner.learn(heads.handover(cell, k * round_s))
        heads_visits.append((cell, k * round_s))
    return battery, heads_visits


@pytest.mark.parametrize(("planner", "profile"), [("tsp", SHORT), ("greedy", SHORT), ("tsp", SHORT_WING),
                                                   ("greedy", SHORT_WING)])
def test_the_loops_ledger_returns_lands_and_takes_off_where_the_simulator_does(planner, profile):
    """A fixed wing at 16.8 m/s on 1-km cells: a straight leg is 59.5 s, one round; with the
    turn onto it, two (the simulator's count, which the loop took from the grid alone before)."""
    sc = _scenario(1, 3, 3.0, hours=4.0, speed=profile.cruise_speed_mps)
    battery, visits = loop_ledger(sc, planner, profile)
    log, stats = fly_vehicle(sc, make_planner(planner, sc.params), profile, run_seed(0, 0))
    if profile.fixed_wing:  # the case is there: a turn makes a one-round leg two
        n = sc.grid.n_cells
        assert any(battery.energy.leg(c, t, 0.0)[1] > sc.leg_rounds[c][t] for c in range(n) for t in range(n))
    assert [v.cell for v in log.visits] == [cell for cell, _ in visits]
    assert [v.arrival_s for v in log.visits] == pytest.approx([at for _, at in visits])
    assert battery.stats() == stats and stats.flights >= 5


def test_a_path_is_priced_at_cruise_where_it_moves_and_at_hold_where_it_hovers():
    t = np.array([0.0, 10_000.0, 70_000.0])  # ms: hover 10 s, fly 60 s, then hover
    moving = np.array([0.0, 12.0, 0.0])
    wh = path_energy_wh(SHORT, t, moving, np.zeros(3), until_ms=100_000.0)
    assert wh == pytest.approx((10 * SHORT.hold_w + 60 * SHORT.cruise_w + 30 * SHORT.hold_w) / 3600)
    assert path_energy_wh(SHORT, t, moving, np.zeros(3), until_ms=40_000.0) == pytest.approx(
        (10 * SHORT.hold_w + 30 * SHORT.cruise_w) / 3600)
    assert path_energy_wh(SHORT, np.zeros(0), np.zeros(0), np.zeros(0), 1e6) == 0.0


def test_the_vehicles_report_calls_a_return_only_on_excess_draw_or_a_short_charge():
    sc = _scenario(1, 3, 3.0, hours=4.0, speed=10.0)
    battery = FlightBattery(SHORT, sc)
    far = int(np.argmax(sc.grid.distances[HOME_CELL]))
    start = BatteryReport(100, 0.0, 0.0)
    battery.start_flight(start, 0.0)
    cost, _, _ = battery.energy.visit_cost(HOME_CELL, far, None)
    slack = battery.left_wh - cost - battery.energy.home_wh(far) - battery.energy.reserve_wh
    assert slack > 5.0
    # Drawn just what the path costs: no excess, the ledger decides.
    report = BatteryReport(100, 10.0, 0.0)
    assert battery.excess_wh(report, path_wh=10.0) == 0.0
    assert not battery.must_return(HOME_CELL, far, 0.0, 100.0)
    # Drawn more than the profile says, by more than the slack: home first.
    excess = battery.excess_wh(BatteryReport(80, 10.0 + slack + 1.0, 0.0), path_wh=10.0)
    assert excess == pytest.approx(slack + 1.0)
    assert battery.must_return(HOME_CELL, far, excess, 100.0)
    assert battery.left_for_decision(excess) == pytest.approx(battery.left_wh - excess)
    # A charge that would bring it home below half the reserve: home first, whatever the ledger.
    need = cost + battery.energy.home_wh(far) + battery.energy.reserve_wh / 2
    assert not battery.must_return(HOME_CELL, far, 0.0, need + 0.1)
    assert battery.must_return(HOME_CELL, far, 0.0, need - 0.1)
    assert battery.returns_on_excess == 1 and battery.returns_on_charge == 1


def test_a_report_reads_energy_when_given_else_percent_rounded_down_and_ages_at_hold():
    assert BatteryReport(40, 12.5, 0.0).meter_wh(100.0) == 12.5
    assert BatteryReport(40, None, 0.0).meter_wh(100.0) == pytest.approx(60.0)
    aged = BatteryReport(40, None, 36.0).charge_wh(100.0, hold_w=500.0)
    assert aged == pytest.approx(40.0 - 5.0)
    assert BatteryReport(None, None, 0.0).charge_wh(100.0, 500.0) is None
