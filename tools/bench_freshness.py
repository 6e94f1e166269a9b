"""Benchmark of the `freshness` planner and the clairvoyant reference: time per 700-h run.

On buffalo (aligned starts, 700 h, 100 km) with 4x4, 5x5 and 8x8 grids, pinned to one core:
wall time of one run (flight + metrics), decisions, and the cost per decision; the same run
with the hover hold off (`hover_hold_max = 0`: plan at every round of a hover) shows what the
hold saves, and what it changes in VoI; then one clairvoyant run. Best of `--repeats`.

    python tools/bench_freshness.py
    python tools/bench_freshness.py --grids 4 --repeats 1
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tools.bench_sim import pin_to_one_core  # noqa: E402


def timed_run(scenario, planner) -> tuple[float, float, int]:
    """(seconds, VoI, decisions) of one run."""
    from uavmon.sim.batch import run_seed
    from uavmon.sim.engine import fly
    from uavmon.sim.metrics import flight_metrics

    t0 = time.perf_counter()
    log = fly(scenario, planner, run_seed(0, 0))
    m = flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, scenario.tracks,
                       scenario.events, scenario.horizon_s, scenario.params, scenario.encounter_index)
    return time.perf_counter() - t0, m.voi_total, log.decisions


def best_of(repeats: int, scenario, make_planner) -> tuple[float, float, int]:
    runs = [timed_run(scenario, make_planner()) for _ in range(repeats)]
    return min(runs, key=lambda r: r[0])


def main(argv: list[str]) -> int:
    from tools.shared_data import DATASETS
    from uavmon.model.params import ModelParams
    from uavmon.planners.freshness import FreshnessPlanner, FreshnessSettings
    from uavmon.sim.clairvoyant import ClairvoyantPlanner
    from uavmon.sim.oracle import BufferOracle
    from uavmon.sim.scenario import prepare_scenario
    from uavmon.traces import load_tracks

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grids", default="4,5,8")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"== freshness on buffalo.csv, aligned starts, 700 h, 100 km ({pin_to_one_core()})")
    base = ModelParams()
    tracks = load_tracks(DATASETS / "buffalo.csv", area_w_m=base.area_w_m, area_h_m=base.area_h_m,
                         align_starts=True)
    for n in (int(g) for g in args.grids.split(",")):
        params = base.with_(rows=n, cols=n)
        sc = prepare_scenario(tracks, params, hours=700.0)
        _ = sc.leg_rounds, sc.leg_flight_s, sc.cell_buffers, sc.encounter_index
        held = best_of(args.repeats, sc, partial(FreshnessPlanner, params))
        no_hold = FreshnessSettings(hover_hold_max=0)
        every = best_of(args.repeats, sc, partial(FreshnessPlanner, params, no_hold))
        clair = best_of(1, sc, partial(ClairvoyantPlanner, params, BufferOracle(sc, 0.05)))
        print(f"   {n}x{n}: freshness {held[0]:.2f} s/run, {held[2]:,} decisions "
              f"({1e6 * held[0] / held[2]:.0f} µs each), VoI {held[1]:.0f}")
        print(f"        without the hover hold {every[0]:.2f} s/run, {every[2]:,} decisions, "
              f"VoI {every[1]:.0f} (hold: x{every[0] / held[0]:.1f} faster)")
        print(f"        clairvoyant {clair[0]:.2f} s/run, VoI {clair[1]:.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
