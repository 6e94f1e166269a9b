"""The references beside a comparison: the bound A × events and the clairvoyant (which cheats)."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from sim_kit import REPO_ROOT, scenario, small_params, wandering_world

from uavmon.errors import BadInput
from uavmon.planners import make_planner, parse_planner_list, planner_names
from uavmon.sim.batch import run_once
from uavmon.sim.oracle import BufferOracle
from uavmon.sim.references import bound_summary, clairvoyant_once, parse_reference_list, voi_bound


@pytest.fixture(scope="module")
def small():
    return wandering_world(21, n_animals=4)


def test_the_bound_is_a_times_the_events_up_to_the_horizon():
    # One animal sitting in the SE cell for 2 h 30: events at 0, 60 and 120 min (Δt = 60);
    # the horizon at 2 h leaves out nothing, at 1 h 30 the last one.
    fixes = [(0, m, 500.0, -500.0) for m in range(0, 151, 10)]
    whole = scenario(fixes, hours=2.5)
    assert voi_bound(whole) == 3 * 10.0
    assert voi_bound(scenario(fixes, hours=1.5)) == 2 * 10.0
    summary = bound_summary(whole, {})
    assert summary["reference"] is True and summary["voi_total"] == {"mean": 30.0, "std": 0.0}
    assert summary["voi_curve"] == [20.0, 30.0, 30.0]  # by the end of each hour (t <= 1 h, 2 h, 3 h)
    assert summary["events_collected"]["mean"] == summary["events_generated"] == 3
    assert summary["delay_minutes"]["median"] == 0.0


def test_no_flight_beats_the_bound_and_the_clairvoyant_beats_every_honest_planner(small):
    bound = voi_bound(small)
    clairvoyant = clairvoyant_once(small, 0, 0).voi_total
    assert clairvoyant <= bound
    for name in planner_names():
        honest = np.mean([run_once(small, name, 0, k).voi_total for k in range(3)])
        assert honest < clairvoyant <= bound, name


def test_the_oracle_knows_each_buffer_exactly(small):
    b = small.params.voi_b_per_min / 60.0
    oracle = BufferOracle(small, late_worth=0.1)
    view = oracle.at(3600.0)
    rng = np.random.default_rng(3)
    cells = rng.integers(0, 9, size=50)
    since = rng.uniform(0, 3600.0, size=50)
    at = since + rng.uniform(0, 7200.0, size=50)
    got = view.held(cells, since, at)
    ev = small.events
    for c, s0, a, g in zip(cells, since, at, got, strict=True):
        sel = (ev.cell == c) & (ev.t_s > s0) & (ev.t_s <= a)
        want = np.sum(ev.ir[sel] * (0.9 * np.exp(-b * (a - ev.t_s[sel])) + 0.1))
        assert g == pytest.approx(want, rel=1e-9, abs=1e-9)
    with pytest.raises(ValueError):
        view.held(cells[:1], since[:1], since[:1] + 13 * 3600.0)


def test_the_oracle_values_a_hover_as_the_simulator_collects_it(small):
    # Hover over one cell for 3 h from t = 1 h: each round's end hands over that round's events.
    oracle = BufferOracle(small)
    cell = int(np.argmax(small.events.counts_per_cell()))
    b = small.params.voi_b_per_min
    ev = small.events
    total, start = 0.0, 3600.0
    for k in range(1, 181):
        end = start + k * 60.0
        sel = (ev.cell == cell) & (ev.t_s > end - 60.0) & (ev.t_s <= end)
        total += float(np.sum(ev.ir[sel] * np.exp(-b * (end - ev.t_s[sel]) / 60.0)))
    got = oracle.at(start).hovered(np.array([cell]), np.array([start]), np.array([start + 3 * 3600.0]))[0]
    assert total > 0 and got == pytest.approx(total, rel=1e-12)


def test_the_clairvoyant_cannot_be_picked_as_a_planner():
    assert "clairvoyant" not in planner_names()
    for bad in ("clairvoyant", "all,clairvoyant"):
        with pytest.raises(BadInput):
            parse_planner_list(bad)
    with pytest.raises(BadInput):
        make_planner("clairvoyant", small_params())
    assert parse_reference_list("all") == ["bound", "clairvoyant", "informed", "relaxation", "optimum"]
    with pytest.raises(BadInput):
        parse_reference_list("oracle")


def uavmon(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=REPO_ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_simulate_prints_the_bound_and_adds_references_only_when_asked(tmp_path):
    quick = ["simulate", "--dataset", "zebra:days=1", "--hours", "6", "--runs", "2",
             "--planner", "mdp,freshness"]
    plain = uavmon(*quick, "--json", str(tmp_path / "plain.json"))
    assert plain.returncode == 0, plain.stderr
    assert "bound A × events" in plain.stdout and "clairvoyant" not in plain.stdout
    assert [r["planner"] for r in json.loads((tmp_path / "plain.json").read_text())] == ["mdp", "freshness"]

    both = uavmon(*quick, "--with-references", "--json", str(tmp_path / "refs.json"))
    assert both.returncode == 0, both.stderr
    assert "CHEATS" in both.stdout
    results = json.loads((tmp_path / "refs.json").read_text())
    assert [r["planner"] for r in results] == ["mdp", "freshness", "bound", "clairvoyant", "informed",
                                                "relaxation", "optimum"]
    bound, clairvoyant, informed, relaxation, optimum = results[2:]
    assert clairvoyant["voi_total"]["mean"] <= optimum["voi_total"]["mean"] <= relaxation["voi_total"]["mean"]
    assert informed["voi_total"]["mean"] <= optimum["voi_total"]["mean"]
    assert informed["reference"] and "CHEATS, less" in informed["note"]
    assert relaxation["voi_total"]["mean"] < bound["voi_total"]["mean"]
    assert optimum["solved"]["hours"] == 6 and relaxation["solved"]["method"] == "rounds"
    most = relaxation["events_collected"]["mean"]  # no flight collects more
    assert max(r["events_collected"]["mean"] for r in (*results[:2], clairvoyant, informed, optimum)) <= most
    assert most <= relaxation["events_generated"]
    assert bound["reference"] and clairvoyant["reference"] and "CHEATS" in clairvoyant["note"]
    assert not any(r.get("reference") for r in results[:2])
    assert bound["voi_total"]["mean"] == pytest.approx(10.0 * bound["events_generated"])
    assert math.isclose(results[0]["events_generated"], bound["events_generated"])
    assert clairvoyant["voi_total"]["mean"] >= max(r["voi_total"]["mean"] for r in results[:2])

    bad = uavmon(*quick, "--planner", "clairvoyant")
    assert bad.returncode == 2 and "unknown planner 'clairvoyant'" in bad.stderr
    assert uavmon(*quick, "--reference", "oracle").returncode == 2
    too_big = uavmon(*quick, "--hours", "110", "--dataset", "zebra:days=5", "--reference", "optimum")
    assert too_big.returncode == 2 and too_big.stderr.count("\n") == 1
    assert "--reference optimum: the optimum is solved up to" in too_big.stderr
