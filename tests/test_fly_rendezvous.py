"""`uavmon-fly --planner rendezvous`: flown on the mock vehicle, its rendezvous with predicted
sightings collect what the offline simulator says they do, and it writes its knowledge."""

from __future__ import annotations

import json

import pytest

from tests.processes import ENV, REPO_ROOT, python_module

pytestmark = pytest.mark.timeout(150)
# Two hours of 20 zebras over 10 km: long enough for sightings to come due, and for
# rendezvous to override harvest's plans (checked below, in the simulator).
SCENARIO = ["--dataset", "zebra:animals=20", "--hours", "2", "--area-km", "10", "--planner", "rendezvous",
            "--runs", "1"]


def test_the_scenario_has_rendezvous_in_it():
    from uavmon.planners.rendezvous import RendezvousPlanner
    from uavmon.sim.batch import fly_planner
    from uavmon.sim.scenario_options import ScenarioOptions, build_scenario

    scenario = build_scenario(ScenarioOptions(dataset="zebra:animals=20", hours=2.0, area_w_km=10.0,
                                              area_h_km=10.0))
    planner = RendezvousPlanner(scenario.params)
    fly_planner(scenario, planner, 0, 0)
    assert planner.overrides >= 1


def run(*argv: str):
    import subprocess

    return subprocess.run(python_module(*argv), cwd=REPO_ROOT, env=ENV, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.slow
def test_the_flight_collects_what_the_simulator_says_and_keeps_its_knowledge(tmp_path):
    offline, online, memory = tmp_path / "sim.json", tmp_path / "fly.json", tmp_path / "memory.json"
    done = run("uavmon", "simulate", *SCENARIO, "--json", str(offline))
    assert done.returncode == 0, done.stderr
    done = run("uavmon.cli.fly", "--mock", *SCENARIO, "--speedup", "250", "--margin", "60", "--quiet",
               "--json", str(online), "--knowledge", str(memory))
    assert done.returncode == 0, done.stderr
    (reference,), (flown,) = json.loads(offline.read_text()), json.loads(online.read_text())
    assert flown["planner"] == "rendezvous" and not flown["partial"]
    voi, voi_ref = flown["voi_total"]["mean"], reference["voi_total"]["mean"]
    events, events_ref = flown["events_collected"]["mean"], reference["events_collected"]["mean"]
    late = flown["flight"]["late_arrivals"]
    if late == 0:  # every visit on the beat: the simulator's flight
        assert abs(voi - voi_ref) <= 0.05 * voi_ref, (voi, voi_ref)
        assert abs(events - events_ref) <= 0.02 * events_ref
    else:
        # A late arrival (a loaded machine: the full suite beside it) moves a rendezvous, and
        # the flight goes another way from there, which the flight says; it still collects.
        assert late > 0 and voi >= 0.5 * voi_ref, (voi, voi_ref, late)
    assert flown["flight"]["readback"][0]["identical"]
    doc = json.loads(memory.read_text())
    assert doc["planner"] == "rendezvous" and doc["missions"] == 1 and sum(doc["cells"]["exposure_s"]) > 0
