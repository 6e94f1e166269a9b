"""Benchmark: one 700-h run of `harvest` beside one of `freshness`, in the same process.

On buffalo (aligned starts, 700 h, 100 km) with 4x4, 5x5 and 8x8 grids, pinned to one core:
CPU time of this process for one run (flight + metrics, as `uavmon simulate` does it) of
each planner — CPU time, not wall time, so that waiting for a core that other jobs hold is
not counted —, their ratio, how often harvest planned, and both VoIs. The figure to quote
is the ratio (both timed in the same minute, interleaved); the absolute time is also given
scaled to a `freshness` run of `--freshness-s` seconds (1.8 s on an idle core). Best of
`--repeats` each; each pair, timed back to back, also gives a ratio, and their range and
median are printed beside.

`--floor` also times the same flight with the planner replaced by a replay of harvest's
decisions: what the simulator, the heads and the metrics cost on their own, which no
planner can go below.

    python tools/bench_harvest.py
    python tools/bench_harvest.py --grids 4 --repeats 1
    python tools/bench_harvest.py --floor
    python tools/bench_harvest.py --planner rendezvous   # another planner in harvest's place
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tools.bench_sim import pin_to_one_core  # noqa: E402


class Replay:
    """Flies a recorded list of decisions: the run without any planning."""

    name = "replay"

    def __init__(self, decisions: list[int]) -> None:
        self.decisions = decisions

    def reset(self, grid, start: int, rng) -> None:
        self._next = iter(self.decisions)

    def learn(self, visit) -> None:
        pass

    def decide(self, cell: int, now_s: float) -> int:
        return next(self._next)


def decisions_of(scenario, name: str) -> list[int]:
    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_seed
    from uavmon.sim.engine import fly

    log = fly(scenario, make_planner(name, scenario.params), run_seed(0, 0))
    return log.path_cells[2::2].tolist()  # the path holds (start, then each leg's target twice)


def timed_run(scenario, name: str, planner=None) -> tuple[float, float, int]:
    """(CPU seconds, VoI, plans made; -1 if the planner does not count them) of one run."""
    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_seed
    from uavmon.sim.engine import fly
    from uavmon.sim.metrics import flight_metrics

    planner = planner if planner is not None else make_planner(name, scenario.params)
    t0 = time.process_time()
    log = fly(scenario, planner, run_seed(0, 0))
    m = flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, scenario.tracks,
                       scenario.events, scenario.horizon_s, scenario.params, scenario.encounter_index)
    return time.process_time() - t0, m.voi_total, int(getattr(planner, "plans", -1))


def main(argv: list[str]) -> int:
    from tools.shared_data import DATASETS
    from uavmon.model.params import ModelParams
    from uavmon.sim.scenario import prepare_scenario
    from uavmon.traces import load_tracks

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grids", default="4,5,8")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--floor", action="store_true", help="also time a replay of harvest's flight")
    ap.add_argument("--planner", default="harvest", help="the planner timed (e.g. rendezvous)")
    ap.add_argument("--freshness-s", type=float, default=1.8,
                    help="a freshness run's seconds on an idle core, to scale harvest's by the ratio")
    args = ap.parse_args(argv)
    from uavmon.planners import parse_planner_list

    (name,) = parse_planner_list(args.planner)
    print(f"== {name} beside freshness on buffalo.csv, aligned starts, 700 h, 100 km ({pin_to_one_core()})")
    base = ModelParams()
    tracks = load_tracks(DATASETS / "buffalo.csv", area_w_m=base.area_w_m, area_h_m=base.area_h_m,
                         align_starts=True)
    ratios = []
    for n in (int(g) for g in args.grids.split(",")):
        params = base.with_(rows=n, cols=n)
        sc = prepare_scenario(tracks, params, hours=700.0)
        _ = sc.leg_rounds, sc.leg_flight_s, sc.cell_buffers, sc.encounter_index
        fresh, harvest = [], []
        for _ in range(args.repeats):  # interleaved, so both meet the same load
            fresh.append(timed_run(sc, "freshness"))
            harvest.append(timed_run(sc, name))
        f = min(fresh, key=lambda r: r[0])
        h = min(harvest, key=lambda r: r[0])
        ratio = h[0] / f[0]
        ratios.append(ratio)
        # each pair was timed back to back: their ratios' median shrugs off a slow minute
        pairs = sorted(hr[0] / fr[0] for fr, hr in zip(fresh, harvest, strict=True))
        median = statistics.median(pairs)
        print(f"   {n}x{n}: freshness {f[0]:.3f} CPU s/run (VoI {f[1]:.0f}); {name} {h[0]:.3f} CPU s/run "
              f"(VoI {h[1]:.0f}, {h[2]:,} plans); ratio {ratio:.3f} -> "
              f"{ratio * args.freshness_s:.3f} s at a {args.freshness_s:g}-s freshness run; "
              f"pairs {pairs[0]:.3f}-{pairs[-1]:.3f}, median {median:.3f}")
        if args.floor:
            replay = Replay(decisions_of(sc, name))
            floor = min(timed_run(sc, "replay", replay) for _ in range(args.repeats))
            assert abs(floor[1] - h[1]) <= 1e-9 * max(1.0, h[1]), "the replay must fly the planner's flight"
            print(f"         the same flight replayed without planning: {floor[0]:.3f} CPU s "
                  f"(ratio {floor[0] / f[0]:.3f}); {name}'s own share {h[0] - floor[0]:.3f} s")
    print(f"   worst ratio {max(ratios):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
