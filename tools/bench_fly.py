"""Benchmark of the closed loop: 70 simulated hours of the default scenario, as a user flies it.

    python tools/bench_fly.py                    # both mock flavours, the default scenario
    python tools/bench_fly.py --autopilot px4 --speedup 6000
    python tools/bench_fly.py --profile          # where the loop's own process spends its time

Each flight is `uavmon-fly --mock --json` in a process of its own (the mock vehicle in
another, as `--mock` runs it): synthetic zebra, MDP, 4x4 over 100 km, 70 h. Reported per
flavour: the wall time of the whole command (mock start, connection, takeoff, the 70 hours,
return and landing) and of the flight alone, the speed as simulated seconds per wall second,
the idle time between cells (vehicle seconds the UAV waited beyond a hold for its next
waypoint, how many waits, the longest), decisions, uploads, retries, short and late visits,
and the VoI and events next to `uavmon simulate`'s for the same seed (the closed loop is the
offline run exactly when no wait cost a round).

`--profile` runs the command under cProfile and prints its top functions by own time.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_WALL_S = 60.0
HORIZON_S = 70 * 3600.0


def fly(autopilot: str, speedup: float | None, extra: list[str], profile: Path | None) -> tuple[dict, float]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "fly.json"
        args = ["--mock", "--autopilot", autopilot, "--quiet", "--json", str(out), *extra]
        if speedup is not None:
            args += ["--speedup", str(speedup)]
        runner = ["-m", "cProfile", "-o", str(profile), "-m"] if profile else ["-m"]
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
        started = time.perf_counter()
        done = subprocess.run([sys.executable, *runner, "uavmon.cli.fly", *args], cwd=ROOT, env=env,
                              capture_output=True, text=True)
        wall = time.perf_counter() - started
        if done.returncode != 0:
            raise SystemExit(f"uavmon-fly failed ({done.returncode}): {done.stderr.strip()}")
        return json.loads(out.read_text())[0], wall


def offline(extra: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sim.json"
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
        subprocess.run([sys.executable, "-m", "uavmon", "simulate", "--planner", "mdp", "--runs", "1",
                        "--json", str(out), *extra], cwd=ROOT, env=env, check=True, capture_output=True)
        return json.loads(out.read_text())[0]


def show_profile(path: Path, top: int = 25) -> None:
    import pstats

    stats = pstats.Stats(str(path))
    stats.sort_stats("tottime").print_stats(top)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--autopilot", choices=["ardupilot", "px4", "both"], default="both")
    parser.add_argument("--speedup", type=float, default=None,
                        help="the mock's speedup (default: uavmon-fly's)")
    parser.add_argument("--profile", action="store_true", help="profile the uavmon-fly process")
    args, extra = parser.parse_known_args()
    flavours = ["ardupilot", "px4"] if args.autopilot == "both" else [args.autopilot]
    reference = offline(extra)
    print(f"uavmon simulate (offline): VoI {reference['voi_total']['mean']:.2f}, "
          f"events {reference['events_collected']['mean']:.0f} / {reference['events_generated']}")
    failed = False
    for autopilot in flavours:
        profile = Path(tempfile.mkstemp(suffix=".prof")[1]) if args.profile else None
        result, wall = fly(autopilot, args.speedup, extra, profile)
        f = result["flight"]
        flight_wall = f["wall_s"]["total"]
        hours = result["parameters"]["hours"]
        idle = f["idle_s"]
        same = (abs(result["voi_total"]["mean"] - reference["voi_total"]["mean"]) < 1e-6
                and result["events_collected"]["mean"] == reference["events_collected"]["mean"])
        print(f"\n{f['autopilot']} at {f['speedup']:g}x, {hours:g} simulated hours:")
        simulated = hours * 3600
        print(f"  wall {wall:.1f} s for the whole command, {flight_wall:.1f} s for the flight "
              f"(takeoff to landing): {simulated / wall:,.0f}x / {simulated / flight_wall:,.0f}x real time")
        print(f"  idle between cells: {idle['total']:.1f} vehicle s in {idle['waits']} waits "
              f"(longest {idle['max_wait']:.1f} s); margin {f['margin_s']:g} s, "
              f"cruise {f['cruise_mps']:.2f} m/s")
        print(f"  decisions {f['decisions']['mean']:.0f}, uploads {f['uploads']}, retries {f['retries']}, "
              f"short visits {f['short_visits']}, late arrivals {f['late_arrivals']}, "
              f"restarts {f['restarts']}, offers {f['offers']}, read-back {f['readback']}")
        print(f"  VoI {result['voi_total']['mean']:.2f}, events {result['events_collected']['mean']:.0f} "
              f"({'identical to' if same else 'differs from'} the offline run)")
        if wall > TARGET_WALL_S:
            failed = True
            print(f"  MISSED the target of {TARGET_WALL_S:g} s")
        if profile is not None:
            show_profile(profile)
            profile.unlink()
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
