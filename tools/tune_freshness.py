"""Choose the `freshness` (or `harvest`, `rendezvous`: `--planner NAME`) planner's numbers on data it is
NOT reported on.

The tuning set is the synthetic generators drawn with other seeds than the reported runs
(zebra and tortoise, seeds 1-3, their default spans, 4x4 / 5x5 / 8x8 grids); docs/results.md's
"Beyond the paper" table reports seed 0 and the real buffalo and coati tracks, which this
tool never reads. Each setting is scored against the paper's MDP on the same scenario
(10 runs of MDP; `freshness` draws no random numbers, so one run is all its runs):

    ratio      VoI / MDP's mean VoI        (geometric mean and worst over the set)
    collected  share of events collected   (mean and worst)
    delay      scenarios where its median delay is below MDP's

    python tools/tune_freshness.py                              # the defaults
    python tools/tune_freshness.py --set '{"late_worth": 0.1}'  # one or more settings
    python tools/tune_freshness.py --around '{"window_min": [60, 180], "late_worth": [0.02, 0.1]}'
    python tools/tune_freshness.py --planner harvest --clairvoyant   # also VoI / clairvoyant
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

DATASETS = ("zebra", "tortoise")
SEEDS = (1, 2, 3)
GRIDS = (4, 5, 8)
MDP_RUNS = 10


def tuning_scenarios(seeds: tuple[int, ...] = SEEDS) -> list[tuple[str, Any]]:
    from uavmon.sim.scenario_options import ScenarioOptions, build_scenario

    out = []
    for dataset in DATASETS:
        for seed in seeds:
            for n in GRIDS:
                label = f"{dataset} seed {seed} {n}x{n}"
                options = ScenarioOptions(dataset=dataset, rows=n, cols=n, seed=seed)
                out.append((label, build_scenario(options)))
    return out


def mdp_baseline(label: str, scenario: Any) -> tuple[float, float]:
    """(mean VoI, median delay) of MDP over its runs, with the scenario's seed."""
    import numpy as np

    from uavmon.sim.batch import run_planner

    seed = int(label.split("seed ")[1].split()[0])
    runs = run_planner(scenario, "mdp", MDP_RUNS, seed)
    return (float(np.mean([r.voi_total for r in runs])),
            float(np.median(np.concatenate([r.delays_min for r in runs]))))


def clairvoyant_baseline(scenario: Any) -> float:
    """VoI of the clairvoyant reference (freshness's planning fed the truth)."""
    from uavmon.sim.references import clairvoyant_once

    return clairvoyant_once(scenario, 0, 0).voi_total


def planner_kind(name: str) -> tuple[Any, Any]:
    """(planner class, settings class) of a tunable planner."""
    if name == "rendezvous":
        from uavmon.planners.rendezvous import RendezvousPlanner, RendezvousSettings

        return RendezvousPlanner, RendezvousSettings
    if name == "harvest":
        from uavmon.planners.harvest import HarvestPlanner, HarvestSettings

        return HarvestPlanner, HarvestSettings
    from uavmon.planners.freshness import FreshnessPlanner, FreshnessSettings

    return FreshnessPlanner, FreshnessSettings


def evaluate(settings: Any, scenarios: list[tuple[str, Any]],
             baselines: dict[str, tuple[float, float]], planner: str = "freshness",
             clairvoyant: dict[str, float] | None = None) -> dict:
    import numpy as np

    from uavmon.sim.batch import run_seed
    from uavmon.sim.engine import fly
    from uavmon.sim.metrics import flight_metrics

    ratios, collected, delay_wins, rows, to_clair = [], [], 0, [], []
    cls, _ = planner_kind(planner)
    t0 = time.perf_counter()
    for label, sc in scenarios:
        log = fly(sc, cls(sc.params, settings), run_seed(0, 0))
        m = flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, sc.tracks, sc.events,
                           sc.horizon_s, sc.params, sc.encounter_index)
        mdp_voi, mdp_median = baselines[label]
        ratio = m.voi_total / mdp_voi
        share = m.events_collected / max(m.events_generated, 1)
        median = float(np.median(m.delays_min)) if len(m.delays_min) else math.inf
        ratios.append(ratio)
        collected.append(share)
        delay_wins += median < mdp_median
        if clairvoyant is not None:
            to_clair.append(m.voi_total / clairvoyant[label])
        rows.append((label, ratio, share, median, mdp_median, to_clair[-1] if to_clair else math.nan))
    return {
        "geo_ratio": math.exp(sum(math.log(r) for r in ratios) / len(ratios)), "min_ratio": min(ratios),
        "mean_collected": sum(collected) / len(collected), "min_collected": min(collected),
        "delay_wins": delay_wins, "n": len(scenarios), "seconds": time.perf_counter() - t0, "rows": rows,
        "geo_clair": math.exp(sum(math.log(r) for r in to_clair) / len(to_clair)) if to_clair else math.nan,
        "min_clair": min(to_clair) if to_clair else math.nan,
    }


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", action="append", default=[], metavar="JSON",
                    help="a setting as JSON overrides of the defaults (repeatable)")
    ap.add_argument("--around", metavar="JSON", help="vary one number at a time around the defaults")
    ap.add_argument("--rows", action="store_true", help="print every scenario, not only the summary")
    ap.add_argument("--planner", default="freshness", choices=("freshness", "harvest", "rendezvous"))
    ap.add_argument("--clairvoyant", action="store_true", help="also VoI / the clairvoyant reference's")
    ap.add_argument("--seeds", default=",".join(map(str, SEEDS)),
                    help="the generators' seeds (never 0: the reported one); e.g. 1-6 as 1,2,3,4,5,6")
    args = ap.parse_args(argv)
    try:
        seeds = tuple(int(x) for x in args.seeds.split(","))
    except ValueError:
        ap.error(f"--seeds: not a list of integers: {args.seeds!r}")
    if 0 in seeds:
        ap.error("--seeds: seed 0 is the reported one, not a tuning seed")
    _, settings_class = planner_kind(args.planner)

    variants: list[dict[str, Any]] = [json.loads(s) for s in args.set] or [{}]
    if args.around:
        variants = [{}] + [{k: v} for k, values in json.loads(args.around).items() for v in values]
    scenarios = tuning_scenarios(seeds)
    baselines = {label: mdp_baseline(label, sc) for label, sc in scenarios}
    clair = {label: clairvoyant_baseline(sc) for label, sc in scenarios} if args.clairvoyant else None
    print(f"{len(scenarios)} tuning scenarios: {', '.join(DATASETS)} x seeds {seeds} x grids {GRIDS}")
    print(f"{'setting':48s} {'VoI/MDP geo':>11s} {'worst':>6s} {'collected':>9s} {'worst':>6s} "
          f"{'delay<MDP':>9s} {'s':>5s}" + ("  VoI/clairvoyant geo, worst" if clair else ""))
    for overrides in variants:
        settings = dataclasses.replace(settings_class(), **overrides)
        r = evaluate(settings, scenarios, baselines, args.planner, clair)
        name = json.dumps(overrides) if overrides else "defaults"
        print(f"{name:48s} {r['geo_ratio']:11.3f} {r['min_ratio']:6.2f} {r['mean_collected']:9.4f} "
              f"{r['min_collected']:6.3f} {r['delay_wins']:>5d}/{r['n']:<3d} {r['seconds']:5.1f}"
              + (f"  {r['geo_clair']:.3f} {r['min_clair']:.2f}" if clair else ""), flush=True)
        if args.rows:
            for label, ratio, share, median, mdp_median, to_clair in r["rows"]:
                print(f"    {label:24s} x{ratio:.2f}  collected {share:.4f}  median {median:.0f} "
                      f"(mdp {mdp_median:.0f})  /clairvoyant {to_clair:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
