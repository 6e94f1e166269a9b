"""Vehicle profiles and the simulator on a battery (issue 14, offline half).

- profiles: TOML round trip through `uavmon vehicle show`, every bad field one line, exit 2;
- the energy rules: leg times, turns, the reach check before any flight;
- the safety layer: the UAV never dips below the reserve (property test over random
  profiles and grids), lands, turns around, resumes; the paper's unlimited UAV unchanged;
- freshness with its own returns beats freshness behind the plain layer.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from sim_kit import random_walk_tracks

import uavmon.cli.fly
import uavmon.cli.main
from uavmon.errors import BadInput
from uavmon.model.energy import FlightEnergy, check_vehicle, heading_change
from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.vehicle import (
    FIXED_WING,
    MULTIROTOR,
    VehicleProfile,
    builtin,
    builtin_names,
    load_profile,
    profile_from_mapping,
    tomllib,
    vehicle_profile,
)
from uavmon.planners import make_planner
from uavmon.sim.batch import run_once, run_seed, vehicle_metrics
from uavmon.sim.endurance import HOME_CELL, fly_vehicle
from uavmon.sim.engine import fly
from uavmon.sim.scenario import prepare_scenario

pytestmark = pytest.mark.timeout(120)


def run_main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = uavmon.cli.main.main(argv)
    return code, out.getvalue(), err.getvalue()


# -- profiles ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", builtin_names())
def test_show_then_load_gives_the_same_profile(tmp_path, name):
    code, text, _ = run_main(["vehicle", "show", name])
    assert code == 0
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    assert load_profile(path) == builtin(name)
    assert vehicle_profile(str(path)) == builtin(name)


def test_list_names_every_builtin():
    code, text, _ = run_main(["vehicle", "list"])
    assert code == 0
    assert [line.split()[0] for line in text.splitlines()] == builtin_names()


def test_minutes_form_is_the_energy_form_scaled():
    text = 'kind = "multirotor"\ncruise_min = 25\nhold_min = 20\nreserve = 0.25\n'
    profile = profile_from_mapping(tomllib.loads(text), "x.toml")
    assert profile.cruise_minutes == pytest.approx(25) and profile.hold_minutes == pytest.approx(20)
    assert profile.reserve_wh == pytest.approx(0.25 * profile.energy_wh)


BAD_PROFILES = [
    ("speed = 3\n", "unknown key 'speed'"),
    ('kind = "helicopter"\ncruise_min = 20\nhold_min = 20\n', "kind = 'helicopter'"),
    ('cruise_min = "twenty"\nhold_min = 20\n', "cruise_min = 'twenty': expected a number"),
    ("cruise_min = true\nhold_min = 20\n", "cruise_min = True: expected a number"),
    ("cruise_min = 20\nhold_min = 20\nreserve = 1.5\n", "reserve = 1.5: must be within [0, 0.95]"),
    ("cruise_min = -3\nhold_min = 20\n", "cruise_min = -3: must be within (0, 100000]"),
    ("cruise_min = 20\nhold_min = 20\nloiter_radius_m = 40\n", "loiter_radius_m = 40: only a fixed-wing"),
    ('kind = "fixed-wing"\ncruise_speed_mps = 16\ncruise_min = 90\nhold_min = 80\n', "needs loiter_radius_m"),
    ("energy_wh = 100\ncruise_w = 300\n", "missing hold_w"),
    ("energy_wh = 100\ncruise_w = 300\nhold_w = 300\ncruise_min = 3\n", "not both"),
    ("cruise_min = 20\nhold_min = nan\n", "hold_min = nan: expected a finite number"),
    ("cruise_min = [20\n", "not TOML"),
]


@pytest.mark.parametrize(("text", "expected"), BAD_PROFILES)
def test_a_bad_profile_is_one_line_naming_file_key_and_value(tmp_path, text, expected):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    code, out, err = run_main(["simulate", "--vehicle", str(path), "--runs", "1", "--hours", "1"])
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert str(path) in lines[0] and expected in lines[0], lines[0]


def test_an_unknown_name_is_refused():
    code, _, err = run_main(["vehicle", "show", "blimp"])
    assert code == 2 and "'blimp' is neither a built-in profile" in err


# -- the energy rules -----------------------------------------------------------------------
def test_turns_cost_time_only_for_a_fixed_wing():
    wing, quad = builtin(FIXED_WING), builtin("quad")
    params = ModelParams(area_w_m=4000, area_h_m=4000, rows=2, cols=2, speed_mps=wing.cruise_speed_mps)
    grid = Grid(2, 2, 4000, 4000)
    for profile, turn_s in ((wing, 180 / 25), (quad, 0.0)):
        energy = FlightEnergy(profile, grid, params, HOME_CELL)
        east = energy.heading(0, 1)
        straight = energy.leg(0, 1, None)[0]
        reversed_ = energy.leg(1, 0, east)[0]  # back the way it came: a half circle first
        assert reversed_ - straight == pytest.approx(turn_s)
    assert heading_change(0.0, math.pi / 2) == pytest.approx(math.pi / 2)
    assert heading_change(3.0, -3.0) == pytest.approx(2 * math.pi - 6.0)


def test_a_quad_that_cannot_reach_the_farthest_cell_is_refused_before_any_flight():
    code, out, err = run_main(["simulate", "--vehicle", "quad", "--runs", "1"])
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert "cell 15, 106.1 km from home, is out of reach" in err


def test_a_fixed_wing_must_loiter_inside_the_heads_range():
    wide = VehicleProfile("wide", FIXED_WING, 16.0, 300.0, 150.0, 160.0, 0.2, 10.0, 80.0, 20.0)
    with pytest.raises(BadInput, match="loiter_radius_m = 80 is outside the cluster heads' 50 m range"):
        check_vehicle(wide, ModelParams(area_w_m=5000, area_h_m=5000, speed_mps=16.0))
    slow_turn = VehicleProfile("slow", FIXED_WING, 16.0, 300.0, 150.0, 160.0, 0.2, 10.0, 50.0, 5.0)
    with pytest.raises(BadInput, match="tightest circle is 183 m"):
        check_vehicle(slow_turn, ModelParams(area_w_m=5000, area_h_m=5000, speed_mps=16.0))


# -- the safety layer -----------------------------------------------------------------------
def _scenario(seed: int, n: int, side_km: float, hours: float, speed: float):
    params = ModelParams(area_w_m=side_km * 1000, area_h_m=side_km * 1000, rows=n, cols=n, speed_mps=speed,
                         dt_stay_s=1800.0)
    tracks = random_walk_tracks(np.random.default_rng(seed), 4, hours, side_km * 1000, fix_min=20.0,
                                step_m=side_km * 150)
    return prepare_scenario(tracks, params, hours)


profiles = st.builds(
    lambda kind, speed, minutes, hold, reserve, turnaround: VehicleProfile(
        "random", kind, speed, 100.0, 6000.0 / minutes, 6000.0 / hold, reserve, turnaround,
        50.0 if kind == FIXED_WING else None, 25.0 if kind == FIXED_WING else None),
    st.sampled_from([MULTIROTOR, FIXED_WING]), st.floats(8.0, 20.0), st.floats(12.0, 90.0),
    st.floats(10.0, 90.0), st.floats(0.0, 0.5), st.floats(0.0, 40.0))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(profile=profiles, n=st.integers(1, 4), side_km=st.floats(0.5, 4.0), seed=st.integers(0, 3),
       planner=st.sampled_from(["mdp", "greedy", "tsp", "random", "freshness"]))
def test_the_uav_never_runs_below_the_reserve(profile, n, side_km, seed, planner):
    sc = _scenario(seed, n, side_km, hours=3.0, speed=profile.cruise_speed_mps)
    try:
        check_vehicle(profile, sc.params)
    except BadInput:
        event("refused before any flight")
        return
    event("flown")
    log, stats = fly_vehicle(sc, make_planner(planner, sc.params), profile, run_seed(seed, 0))
    assert stats.lowest_wh >= profile.reserve_wh - 1e-6
    assert stats.energy_wh > 0 and stats.flights >= 1
    assert np.all(np.diff(log.path_t_s) >= 0)
    on_the_ground = stats.ground_s
    assert on_the_ground >= (stats.flights - 1) * profile.turnaround_s - 1e-6


def test_a_short_battery_lands_turns_around_and_resumes():
    sc = _scenario(1, 3, 3.0, hours=4.0, speed=10.0)
    profile = VehicleProfile("short", MULTIROTOR, 10.0, 100.0, 6000.0 / 20, 6000.0 / 18, 0.2, 15.0)
    log, stats = fly_vehicle(sc, make_planner("tsp", sc.params), profile, run_seed(0, 0))
    assert stats.flights >= 5  # 4 h on 20-min batteries with 15-min swaps
    assert stats.ground_s >= (stats.flights - 1) * 15 * 60
    assert stats.lowest_wh >= profile.reserve_wh - 1e-9
    # every landing is at home, and events kept arriving while the UAV was on the ground
    stops = np.flatnonzero(np.diff(log.path_t_s) >= 15 * 60)
    assert len(stops) >= stats.flights - 1
    assert all(log.path_cells[i] == HOME_CELL and log.path_cells[i + 1] == HOME_CELL for i in stops)
    metrics = run_once(sc, "tsp", 0, 0, profile)
    assert metrics.endurance == stats and metrics.events_collected > 0


@pytest.mark.parametrize("planner", ["mdp", "tsp", "freshness"])
def test_unlimited_is_the_paper_engine_exactly(planner):
    sc = _scenario(2, 3, 3.0, hours=3.0, speed=1000 / 60)
    plain = fly(sc, make_planner(planner, sc.params), run_seed(0, 1))
    layered, _ = fly_vehicle(sc, make_planner(planner, sc.params), builtin("unlimited"), run_seed(0, 1))
    assert np.array_equal(plain.path_t_s, layered.path_t_s)
    assert np.array_equal(plain.path_cells, layered.path_cells)
    assert [(v.cell, v.arrival_s, v.n_events) for v in plain.visits] == \
           [(v.cell, v.arrival_s, v.n_events) for v in layered.visits]


def test_unlimited_simulate_json_is_unchanged_by_the_option(tmp_path):
    base = ["simulate", "--grid", "3", "--hours", "6", "--runs", "2", "--planner", "mdp,freshness"]
    assert run_main([*base, "--json", str(tmp_path / "a.json")])[0] == 0
    assert run_main([*base, "--vehicle", "unlimited", "--json", str(tmp_path / "b.json")])[0] == 0
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    assert "flights" not in (tmp_path / "a.json").read_text()


def test_simulate_json_on_a_battery_has_flights_ground_time_and_energy(tmp_path):
    out = tmp_path / "q.json"
    code, table, _ = run_main(["simulate", "--vehicle", "quad", "--area-km", "8", "--hours", "6",
                               "--runs", "2", "--planner", "tsp", "--json", str(out)])
    assert code == 0 and "hours on the ground" in table
    (result,) = json.loads(out.read_text())
    assert result["parameters"]["vehicle"]["name"] == "quad"
    assert result["flights"]["mean"] > 3 and result["ground_hours"]["mean"] > 0.5
    assert result["energy_wh"]["mean"] > 200
    assert {"flights", "ground_hours", "energy_wh"} <= set(result["per_run"][0])


def test_freshness_planning_its_own_returns_beats_the_plain_layer():
    sc = _scenario(3, 4, 6.0, hours=12.0, speed=12.0)
    profile = VehicleProfile("q", MULTIROTOR, 12.0, 100.0, 6000.0 / 25, 6000.0 / 22, 0.2, 10.0)
    own, plain = (vehicle_metrics(sc, make_planner("freshness", sc.params), profile, run_seed(0, 0),
                                  own_returns=flag) for flag in (True, False))
    assert own.endurance is not None and own.endurance.flights > 10
    assert own.voi_total > plain.voi_total


def test_a_sweep_over_vehicles_writes_what_simulate_writes(tmp_path):
    common = ["--dataset", "zebra", "--hours", "4", "--area-km", "8", "--planner", "tsp", "--runs", "2"]
    code, _, err = run_main(["sweep", *common, "--param", "vehicle=unlimited,quad", "--workers", "1",
                             "--no-progress", "--out", str(tmp_path / "sweep")])
    assert code == 0, err
    cells = {json.loads(p.read_text())[0]["parameters"].get("vehicle", {}).get("name"): p
             for p in (tmp_path / "sweep" / "cells").glob("*.json")}
    assert set(cells) == {None, "quad"}
    assert run_main(["simulate", *common, "--vehicle", "quad", "--json", str(tmp_path / "q.json")])[0] == 0
    assert cells["quad"].read_bytes() == (tmp_path / "q.json").read_bytes()


def test_export_flies_the_vehicle_speed_and_a_fixed_wing_loiters_at_each_cell(tmp_path):
    out = tmp_path / "wing.waypoints"
    code, text, err = run_main(["export", "--planner", "tsp", "--area-km", "10", "--vehicle", "fixed-wing",
                                "-o", str(out)])
    assert code == 0, err
    rows = [line.split("\t") for line in out.read_text().splitlines()[1:]]
    loiters = [r for r in rows if r[3] == "19"]
    one_circle_s = 2 * math.pi * 40 / (60 / 3.6)  # round the 40-m loiter at 60 km/h
    assert len(loiters) == 17 and all(float(r[6]) == 40.0 and float(r[4]) >= one_circle_s for r in loiters)
    (speed,) = [r for r in rows if r[3] == "178"]
    assert float(speed[4]) == 0.0 and float(speed[5]) == pytest.approx(60 / 3.6, abs=1e-5)  # airspeed
    quad = tmp_path / "quad.waypoints"
    code, text, _ = run_main(["export", "--planner", "tsp", "--area-km", "10", "--vehicle", "quad",
                              "-o", str(quad)])
    rows = [line.split("\t") for line in quad.read_text().splitlines()[1:]]
    assert code == 0 and not [r for r in rows if r[3] == "19"]
    assert float(next(r for r in rows if r[3] == "178")[5]) == 15.0
    assert "fly it in parts, with a swap between them" in text  # a 16-cell tour is more than one pack


def test_export_and_fly_refuse_an_unreachable_network_before_anything_starts(tmp_path):
    code, _, err = run_main(["export", "--planner", "tsp", "--vehicle", "quad",
                             "-o", str(tmp_path / "x.plan")])
    assert code == 2 and "is out of reach" in err and not (tmp_path / "x.plan").exists()
    out, errs = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(errs):
        code = uavmon.cli.fly.main(["--mock", "--vehicle", "quad", "--hours", "1"])
    assert code == 2 and errs.getvalue().count("\n") == 1 and "is out of reach" in errs.getvalue()
