"""`uavmon-fly --vehicle` on the mock's battery, as a user runs it (subprocesses): it returns
for fresh batteries at the rounds `uavmon simulate` does, lands, has the pack reset, takes
off again and resumes; its VoI, events, flights and time on the ground agree with the
simulator's, no event is lost or counted twice, and it lands before the pack runs flat."""

from __future__ import annotations

import json

import pytest

from sitl_mock.raw_gcs import RawGcs
from tests.test_fly_cli import run

pytestmark = pytest.mark.timeout(300)
SCENARIO = ["--dataset", "zebra:animals=100", "--runs", "1"]
# 250x with a 10-s margin: 40 ms of wall time per decision, and legs only a little faster than
# the plan's, so the longer holds cost the pack little more than the plan says.
FAST = ["--speedup", "250", "--margin", "10", "--quiet"]
SHORT_QUAD = """
name = "short-quad"
cruise_speed_mps = 15.0
cruise_min = 16.0
hold_min = 13.0
reserve = 0.3
turnaround_min = 3.0
"""


def fly_and_simulate(tmp_path, *args: str) -> tuple[dict, dict]:
    out, ref = tmp_path / "fly.json", tmp_path / "simulate.json"
    done = run("uavmon.cli.fly", "--mock", *SCENARIO, *args, *FAST, "--json", str(out), timeout=280)
    assert done.returncode == 0, done.stderr
    offline = run("uavmon", "simulate", *SCENARIO, *args, "--json", str(ref))
    assert offline.returncode == 0, offline.stderr
    return json.loads(out.read_text())[0], json.loads(ref.read_text())[0]


def check_swaps(online: dict, reference: dict, min_swaps: int) -> None:
    flight = online["flight"]
    detail = (f"online VoI {online['voi_total']} events {online['events_collected']} flights "
              f"{online['flights']}; offline {reference['voi_total']} {reference['events_collected']} "
              f"{reference['flights']}; idle {flight['idle_s']}, late {flight['late_arrivals']}, "
              f"early returns {flight['returns_on_battery_report']}")
    assert online["runs"] == 1 and not online["partial"], detail
    [swaps] = flight["swaps"]
    landed = [s for s in swaps if "touchdown_s" in s]
    assert len([s for s in landed if "airborne_s" in s]) >= min_swaps, swaps
    # Each landing on the mock's pack with charge left; the pack reset before each take-off.
    assert all(s["battery_pct"] is not None and s["battery_pct"] > 0 for s in landed), swaps
    assert all(s["touchdown_s"] < s["takeoff_s"] for s in landed if s["takeoff_s"] is not None), swaps
    assert all(online["visits"]["mean"] > s["visits_before"] for s in landed if "airborne_s" in s), swaps
    voi, voi_ref = online["voi_total"]["mean"], reference["voi_total"]["mean"]
    events, events_ref = online["events_collected"]["mean"], reference["events_collected"]["mean"]
    assert abs(voi - voi_ref) <= 0.05 * voi_ref, detail
    assert abs(events - events_ref) <= 0.02 * events_ref, detail
    assert online["flights"]["mean"] == reference["flights"]["mean"], detail
    ground, ground_ref = online["ground_hours"]["mean"], reference["ground_hours"]["mean"]
    assert ground == pytest.approx(ground_ref, abs=0.02), detail
    [accounting] = flight["events"]
    assert accounting["lost"] == 0 and accounting["counted_twice"] == 0, accounting
    assert accounting["counted"] == events


@pytest.mark.parametrize("planner", ["tsp", pytest.param("freshness", marks=pytest.mark.slow)])
# freshness plans its own returns (LAND, and decides again after the take-off)
def test_a_short_quad_swaps_its_battery_in_an_hour_as_the_simulator_does(planner, tmp_path):
    profile = tmp_path / "short-quad.toml"
    profile.write_text(SHORT_QUAD)
    online, reference = fly_and_simulate(tmp_path, "--hours", "1", "--area-km", "4", "--vehicle",
                                         str(profile), "--planner", planner)
    check_swaps(online, reference, min_swaps=2)


@pytest.mark.slow
def test_three_hours_on_the_quad_land_for_three_swaps_and_agree_with_the_simulator(tmp_path):
    # 10 km: the quad's 30 minutes are five to nine legs between returns.
    online, reference = fly_and_simulate(tmp_path, "--hours", "3", "--area-km", "10", "--vehicle", "quad",
                                         "--planner", "mdp")
    check_swaps(online, reference, min_swaps=3)
    assert online["flights"]["mean"] >= 4


def test_a_failsafe_set_above_the_reserve_is_refused_before_take_off(tmp_path, mock_process):
    mock = mock_process("--autopilot", "ardupilot", "--speedup", "100", "--battery", "200,400,444",
                        "--link", "udpin:127.0.0.1:0", "--companion-link", "udpin:127.0.0.1:0")
    gcs, heads = mock.connect_strings()
    try:
        operator = RawGcs(int(gcs.rsplit(":", 1)[1]))
        capacity = 7937  # the 200 Wh pack at 25.2 V
        for name, value in (("BATT_LOW_MAH", 0.2 * capacity), ("BATT_FS_LOW_ACT", 2)):
            operator.mav.param_set_send(1, 1, name.encode(), round(value), 6)
            assert operator.wait("PARAM_VALUE", where=lambda m, n=name: m.param_id == n) is not None
        operator.close()
        done = run("uavmon.cli.fly", "--connect", gcs, "--heads-connect", heads, "--origin", "0.2930,36.8990",
                   "--dataset", "zebra:animals=100", "--hours", "1", "--area-km", "10", "--vehicle", "quad",
                   "--margin", "20", "--quiet", timeout=120)
    finally:
        mock.kill()
    assert done.returncode == 1, done.stderr
    assert "low-battery failsafe would return it before the plan does: BATT_LOW_MAH = 1587 mAh" in done.stderr
    assert "not below the 15 % reserve" in done.stderr and "Traceback" not in done.stderr
