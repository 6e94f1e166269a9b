"""Memory across missions, measured: a week of daily 8-h `harvest` (or `--planner rendezvous`)
missions, with and without it.

Day d's mission flies hours 24·(d − 1) + `--start-h` to that + `--mission-h` of the tracks
(buffalo with aligned starts; the synthetic zebra drawn over 8 days, seed 0), each on a fresh
network (the heads hold nothing from before the mission). Without memory every morning
starts from nothing; with it, day d starts from the knowledge file written at the end of
day d − 1 (`--knowledge`: the same `save_knowledge` / `load_knowledge` round trip as
`uavmon simulate --knowledge`). Day 1 is the same either way, so the table shows days 2..7:
VoI without and with memory, their ratio, and the share of events collected.

With `--optimum`, each day's exact optimum (`uavmon.sim.optimum`: the best VoI any flight of
that day could collect, knowing every event) is solved too, and the VoI with and without
memory is given as a share of it: how far a day's mission stays from the best flight once
the planner is no longer starting from nothing. A day too large to solve shows "—".

    python tools/memory_week.py                  # the table in docs/planning-memory.md
    python tools/memory_week.py --grids 4 --datasets zebra
    python tools/memory_week.py --optimum        # the second table there
    python tools/memory_week.py --planner rendezvous --optimum --totals
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

DATASETS = {"buffalo": True, "zebra:days=8": False}  # dataset -> align starts
DAYS = 7


def day_tracks(tracks, start_s: float, length_s: float):
    """The fixes in [start, start + length] (and the first after it), on a clock starting at 0."""
    import numpy as np

    from uavmon.model.tracks import Tracks

    keep = (tracks.t_s >= start_s) & (tracks.t_s <= start_s + length_s)
    after = np.zeros_like(keep)
    same = tracks.animal[1:] == tracks.animal[:-1]
    after[1:] = keep[:-1] & ~keep[1:] & same & (tracks.t_s[1:] > start_s + length_s)
    keep |= after
    return Tracks(tracks.animal[keep], tracks.t_s[keep] - start_s, tracks.x_m[keep], tracks.y_m[keep],
                  list(tracks.names), tracks.source)


def remembering_planner(name: str, params, settings=None):
    """A fresh `harvest` (with `settings`) or `rendezvous` (on harvest with `settings`)."""
    from uavmon.planners.harvest import HarvestPlanner
    from uavmon.planners.rendezvous import RendezvousPlanner

    if name == "rendezvous":
        return RendezvousPlanner(params, harvest=settings)
    return HarvestPlanner(params, settings)


def week(dataset: str, align: bool, n: int, start_h: float, mission_h: float, folder: Path, seed: int = 0,
         settings=None, optimum: bool = False, planner_name: str = "harvest") -> list[dict]:
    """Per day: VoI and collected share without memory and with it (and, with `optimum`,
    the day's exact optimum VoI, None where it is too large to solve)."""
    from tools.shared_data import DATASETS as DATA_DIR
    from uavmon.planners.knowledge import NetworkId, load_knowledge, save_knowledge
    from uavmon.sim.batch import fly_planner
    from uavmon.sim.scenario import prepare_scenario
    from uavmon.sim.scenario_options import ScenarioOptions

    name = str(DATA_DIR / f"{dataset}.csv") if (DATA_DIR / f"{dataset}.csv").is_file() else dataset
    options = ScenarioOptions(dataset=name, rows=n, cols=n, align_starts=align, seed=seed)
    tracks = options.tracks_source().load()
    params = options.params()
    file = folder / f"{dataset.split(':')[0]}-{n}.json"
    rows = []
    for day in range(1, DAYS + 1):
        tr = day_tracks(tracks, ((day - 1) * 24 + start_h) * 3600.0, mission_h * 3600.0)
        scenario = prepare_scenario(tr, params, mission_h, label=f"{dataset} day {day}")
        network = NetworkId.of(scenario.grid)
        fresh = fly_planner(scenario, remembering_planner(planner_name, params, settings), 0, 0)
        planner = remembering_planner(planner_name, params, settings)
        memory = load_knowledge(file, network)
        if memory is not None:
            planner.remember(memory)
        remembered = fly_planner(scenario, planner, 0, 0)
        save_knowledge(file, planner.knowledge(), network, planner_name, planner.prior())
        generated = max(fresh.events_generated, 1)
        rows.append({"day": day, "events": fresh.events_generated, "without": fresh.voi_total,
                     "with": remembered.voi_total, "collected_without": fresh.events_collected / generated,
                     "collected_with": remembered.events_collected / generated})
        if optimum:
            rows[-1]["optimum"] = optimum_voi(scenario)
    return rows


def optimum_voi(scenario) -> float | None:
    """The scenario's exact optimum VoI (flown through the simulator), None past the solver's size."""
    from uavmon.sim.optimum import TooLarge
    from uavmon.sim.references import optimum_once

    try:
        return optimum_once(scenario)[0].voi_total
    except TooLarge:
        return None


def share(voi: float, optimum: float | None) -> str:
    return "—" if not optimum else f"{voi / optimum:.2f}"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--datasets", default=",".join(DATASETS))
    ap.add_argument("--grids", default="4,8")
    ap.add_argument("--start-h", type=float, default=6.0, help="hour of the day a mission starts")
    ap.add_argument("--mission-h", type=float, default=8.0)
    ap.add_argument("--seed", type=int, default=0, help="of the synthetic tracks (tune on others than 0)")
    ap.add_argument("--set", default="{}", metavar="JSON", help="harvest settings to change, e.g. "
                    "'{\"memory_keep\": 0.25}'")
    ap.add_argument("--totals", action="store_true", help="print only each week's totals")
    ap.add_argument("--planner", default="harvest", choices=("harvest", "rendezvous"))
    ap.add_argument("--optimum", action="store_true", help="also solve each day's exact optimum (slower: "
                    "seconds a day at 8x8)")
    args = ap.parse_args(argv)
    import dataclasses
    import json

    from uavmon.planners.harvest import HarvestSettings

    settings = dataclasses.replace(HarvestSettings(), **json.loads(args.set))
    print(f"Daily {args.mission_h:g}-h {args.planner} missions from hour {args.start_h:g} of each day, "
          f"days 2..{DAYS}, seed {args.seed} (`python tools/memory_week.py`)\n")
    head = ("| dataset | grid | day | events | VoI without memory | VoI with memory | with / without "
            "| collected without / with |")
    rule = "|---|---|---:|---:|---:|---:|---:|---:|"
    if args.optimum:
        head, rule = head + " exact optimum | without / optimum | with / optimum |", rule + "---:|---:|---:|"
    print(head)
    print(rule)
    with tempfile.TemporaryDirectory() as tmp:
        for dataset in args.datasets.split(","):
            for n in (int(g) for g in args.grids.split(",")):
                rows = week(dataset, DATASETS.get(dataset, False), n, args.start_h, args.mission_h, Path(tmp),
                            args.seed, settings, args.optimum, args.planner)
                total_without = total_with = 0.0
                optima = [r.get("optimum") for r in rows[1:]]
                for r in rows[1:]:
                    total_without += r["without"]
                    total_with += r["with"]
                    if args.totals:
                        continue
                    ratio = r["with"] / r["without"] if r["without"] else float("nan")
                    line = (f"| {dataset.split(':')[0]} | {n}×{n} | {r['day']} | {r['events']} | "
                            f"{r['without']:.0f} | {r['with']:.0f} | {ratio:.2f} | "
                            f"{100 * r['collected_without']:.1f} % / {100 * r['collected_with']:.1f} % |")
                    if args.optimum:
                        best = r["optimum"]
                        line += (f" {'—' if best is None else f'{best:.0f}'} | {share(r['without'], best)} | "
                                 f"{share(r['with'], best)} |")
                    print(line)
                ratio = total_with / total_without if total_without else float("nan")
                line = (f"| **{dataset.split(':')[0]}** | **{n}×{n}** | **2..{DAYS}** | | "
                        f"**{total_without:.0f}** | **{total_with:.0f}** | **{ratio:.2f}** | |")
                if args.optimum:  # the week's shares only when every day was solved
                    best = None if None in optima else sum(optima)
                    total = "" if best is None else f"**{best:.0f}**"
                    line += f" {total} | **{share(total_without, best)}** | **{share(total_with, best)}** |"
                print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
