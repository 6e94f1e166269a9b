"""Benchmark of the offline simulator: simulated UAV-rounds per second, and a scale run.

1. The paper's evaluation on real tracks: all four planners x 10 runs x 700 h on buffalo
   (aligned starts, 100 km, 4x4), pinned to one core. Timed: the scenario setup shared
   by all runs (events, buffers, encounter index) and the 40 runs (flight + metrics), best
   of several repeats. Then the plain per-round loop (`uavmon.sim.per_round`) over the same
   40 runs, checked to give the same VoI, and the ratio.
2. Scale: a 20x20 grid, 1,000 synthetic zebras over 90 days, 10 runs per planner, in a fresh
   process; wall time per phase and the peak resident memory (ru_maxrss).

    python tools/bench_sim.py                  # both parts
    python tools/bench_sim.py --no-scale       # part 1 only
    python tools/bench_sim.py --json OUT.json  # also write the figures as JSON
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

PLANNERS = ("mdp", "greedy", "tsp", "random")


def pin_to_one_core() -> str:
    if hasattr(os, "sched_setaffinity"):
        core = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {core})
        return f"pinned to core {core}"
    return "not pinned (no sched_setaffinity)"


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def paper_evaluation(runs: int, repeats: int) -> dict:
    from tools.shared_data import DATASETS
    from uavmon.model.params import ModelParams
    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_once, run_seed
    from uavmon.sim.per_round import fly_per_round
    from uavmon.sim.scenario import prepare_scenario
    from uavmon.traces import load_tracks

    params = ModelParams()
    t0 = time.perf_counter()
    tracks = load_tracks(DATASETS / "buffalo.csv", area_w_m=params.area_w_m, area_h_m=params.area_h_m,
                         align_starts=True)
    t_load = time.perf_counter() - t0

    setups, evals, voi = [], [], {}
    for _ in range(repeats):
        t0 = time.perf_counter()
        sc = prepare_scenario(tracks, params, hours=700.0)
        _ = sc.leg_rounds, sc.leg_flight_s, sc.cell_buffers, sc.encounter_index
        t1 = time.perf_counter()
        results = {(p, k): run_once(sc, p, 0, k) for p in PLANNERS for k in range(runs)}
        t2 = time.perf_counter()
        setups.append(t1 - t0)
        evals.append(t2 - t1)
        voi = {key: m.voi_total for key, m in results.items()}
    decisions = sum(m.visits for m in results.values())

    t0 = time.perf_counter()
    naive_voi = {(p, k): fly_per_round(sc, make_planner(p, params), run_seed(0, k)).voi_total
                 for p in PLANNERS for k in range(runs)}
    t_naive = time.perf_counter() - t0
    worst = max(abs(naive_voi[key] - voi[key]) / max(1.0, abs(voi[key])) for key in voi)

    rounds = len(PLANNERS) * runs * sc.n_rounds
    best_eval, best_setup = min(evals), min(setups)
    total = best_setup + best_eval
    return {
        "scenario": f"buffalo.csv, aligned starts, 700 h, 100 km, 4x4, {runs} runs x 4 planners",
        "fixes": tracks.n_fixes, "events": len(sc.events), "uav_rounds": rounds, "visits": decisions,
        "load_s": t_load, "setup_s": best_setup, "runs_s": best_eval,
        "runs_s_median": statistics.median(evals), "total_s": total,
        "rounds_per_s": rounds / best_eval, "rounds_per_s_with_setup": rounds / total,
        "naive_s": t_naive, "naive_rounds_per_s": rounds / t_naive, "speedup": t_naive / total,
        "naive_max_rel_voi_difference": worst,
    }


def scale_run(runs: int, planners: tuple[str, ...]) -> dict:
    from uavmon.model.params import ModelParams
    from uavmon.sim.batch import run_planner
    from uavmon.sim.scenario import prepare_scenario
    from uavmon.traces import load_tracks

    params = ModelParams(rows=20, cols=20)
    phases: dict[str, float] = {}
    t0 = time.perf_counter()
    tracks = load_tracks("zebra:animals=1000,days=90", area_w_m=params.area_w_m, area_h_m=params.area_h_m,
                         seed=0)
    phases["generate tracks"] = time.perf_counter() - t0
    rss_tracks = peak_rss_mb()
    t0 = time.perf_counter()
    sc = prepare_scenario(tracks, params, hours=90 * 24.0)
    _ = sc.leg_rounds, sc.leg_flight_s, sc.cell_buffers, sc.encounter_index
    phases["scenario setup"] = time.perf_counter() - t0
    voi = {}
    for p in planners:
        t0 = time.perf_counter()
        voi[p] = statistics.mean(m.voi_total for m in run_planner(sc, p, runs, seed=0))
        phases[f"{runs} runs {p}"] = time.perf_counter() - t0
    return {
        "scenario": f"zebra:animals=1000,days=90, 20x20 grid, 100 km, {runs} runs x {len(planners)} planners",
        "fixes": tracks.n_fixes, "events": len(sc.events), "uav_rounds": len(planners) * runs * sc.n_rounds,
        "phases_s": phases, "total_s": sum(phases.values()),
        "peak_rss_mb": peak_rss_mb(), "peak_rss_after_tracks_mb": rss_tracks, "mean_voi": voi,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=5, help="timing repeats of part 1 (best is reported)")
    ap.add_argument("--no-scale", action="store_true", help="skip the scale run")
    ap.add_argument("--scale-planners", default=",".join(PLANNERS))
    ap.add_argument("--scale-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--json", metavar="OUT")
    args = ap.parse_args()
    pinned = pin_to_one_core()
    planners = tuple(p for p in args.scale_planners.split(",") if p)
    if args.scale_child:
        print(json.dumps(scale_run(args.runs, planners)))
        return 0

    part1 = paper_evaluation(args.runs, args.repeats)
    print(f"== {part1['scenario']} ({pinned})")
    print(f"   {part1['fixes']} fixes, {part1['events']} events, {part1['uav_rounds']:,} UAV-rounds, "
          f"{part1['visits']:,} visits")
    print(f"   load CSV {part1['load_s']:.3f} s (not counted)")
    print(f"   setup {part1['setup_s']:.3f} s + runs {part1['runs_s']:.3f} s "
          f"(median {part1['runs_s_median']:.3f}) = {part1['total_s']:.3f} s  ->  "
          f"{part1['rounds_per_s_with_setup']:,.0f} rounds/s "
          f"({part1['rounds_per_s']:,.0f} without setup)")
    print(f"   naive per-round loop {part1['naive_s']:.2f} s -> {part1['naive_rounds_per_s']:,.0f} rounds/s; "
          f"speed-up x{part1['speedup']:.1f}; "
          f"same VoI (max rel. diff {part1['naive_max_rel_voi_difference']:.1e})")
    report = {"paper_evaluation": part1}
    if not args.no_scale:
        child = subprocess.run([sys.executable, __file__, "--scale-child", "--runs", str(args.runs),
                                "--scale-planners", ",".join(planners)],
                               capture_output=True, text=True, check=True)
        part2 = json.loads(child.stdout)
        report["scale"] = part2
        print(f"== scale: {part2['scenario']}")
        print(f"   {part2['fixes']:,} fixes, {part2['events']:,} events, {part2['uav_rounds']:,} UAV-rounds")
        for phase, seconds in part2["phases_s"].items():
            print(f"   {phase:24s} {seconds:7.2f} s")
        print(f"   total {part2['total_s']:.1f} s; peak RSS {part2['peak_rss_mb']:.0f} MB "
              f"({part2['peak_rss_after_tracks_mb']:.0f} MB after generating the tracks)")
    if args.json:
        from uavmon.atomic import write_text

        write_text(args.json, json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
