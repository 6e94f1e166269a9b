"""`harvest` against the clairvoyant, the MDP and `freshness` on every dataset x grid of the
README's tables (buffalo and coati: aligned starts, 700 h; zebra and tortoise: their default
spans, seed 0), each exactly as `uavmon simulate … --planner mdp,freshness,harvest
--with-references --runs 10` computes it (same functions, in one process):

    python tools/harvest_table.py                    # the table in docs/planning-harvest.md
    python tools/harvest_table.py --datasets buffalo --grids 4 --no-freshness
    python tools/harvest_table.py --planner rendezvous --no-freshness   # docs/planning-rendezvous.md
    python tools/harvest_table.py --planner rendezvous --no-freshness --informed   # and the present known

Columns: VoI of each; harvest / clairvoyant (target ≥ 0.9); share of events harvest
collects (target ≥ 99 %), and the clairvoyant's; the most any flight could collect
(`uavmon.sim.collectable.unavoidable_misses`); harvest's median delay against the MDP's
(target lower).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

DATASETS = ("buffalo", "coati", "zebra", "tortoise")
GRIDS = (4, 5, 8)
RUNS = 10


def add_cell_arguments(ap: argparse.ArgumentParser, planner: str | None) -> None:
    """--planner, --datasets, --grids: which planner, over which of the twelve cells (no
    --planner when `planner` is None: a tool that flies none)."""
    if planner is not None:
        ap.add_argument("--planner", default=planner, help=f"the planner measured (default: {planner})")
    ap.add_argument("--datasets", default=",".join(DATASETS))
    ap.add_argument("--grids", default=",".join(map(str, GRIDS)))


def known_datasets(text: str) -> list[str]:
    """The comma-separated names of `--datasets`, each one of the four (else `BadInput`)."""
    from uavmon.errors import BadInput

    names = text.split(",")
    for name in names:
        if name not in DATASETS:
            raise BadInput(f"--datasets: unknown dataset {name!r} (choose from {', '.join(DATASETS)})")
    return names


def chosen_cells(ap: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[str, list[tuple[str, int]]]:
    """(the planner, [(dataset, grid), ...]) of `add_cell_arguments`' options ("" without
    --planner); a bad one is one line and status 2 (`ap.error`)."""
    from uavmon.errors import BadInput
    from uavmon.planners import parse_planner_list

    try:
        (planner,) = parse_planner_list(args.planner) if hasattr(args, "planner") else ("",)
        grids = [int(g) for g in args.grids.split(",")]
        datasets = known_datasets(args.datasets)
    except (BadInput, ValueError) as exc:
        ap.error(str(exc))
    return planner, [(name, n) for name in datasets for n in grids]


def scenario_of(name: str, n: int):
    from tools.shared_data import DATASETS as DATA_DIR
    from uavmon.sim.scenario_options import ScenarioOptions, build_scenario

    if name in ("buffalo", "coati"):
        options = ScenarioOptions(dataset=str(DATA_DIR / f"{name}.csv"), rows=n, cols=n, align_starts=True,
                                  hours=700.0)
    else:
        options = ScenarioOptions(dataset=name, rows=n, cols=n)
    return build_scenario(options)


def most_collectable(unavoidable: int, events: int) -> str:
    """"≤ x %" (rounded up: it is an upper bound), marked ✗ where 99 % is out of any flight's reach."""
    import math

    share = 1.0 - unavoidable / max(events, 1)
    return f"≤ {math.ceil(10000 * share - 1e-9) / 100:.2f} %" + (" ✗" if share < 0.99 else "")


def row(name: str, n: int, freshness: bool, planner: str = "harvest", informed: bool = False) -> str:
    import math

    import numpy as np

    from uavmon.sim.batch import run_planner
    from uavmon.sim.collectable import unavoidable_misses
    from uavmon.sim.references import clairvoyant_once, informed_once

    sc = scenario_of(name, n)
    mdp = run_planner(sc, "mdp", RUNS, 0)
    harvest = run_planner(sc, planner, RUNS, 0)[0]
    clairvoyant = clairvoyant_once(sc, 0, 0)
    clair = clairvoyant.voi_total
    mdp_voi = float(np.mean([m.voi_total for m in mdp]))
    mdp_median = float(np.median(np.concatenate([m.delays_min for m in mdp])))
    median = float(np.median(harvest.delays_min)) if len(harvest.delays_min) else float("nan")
    share = harvest.events_collected / max(harvest.events_generated, 1)
    to_clair = harvest.voi_total / clair
    cells = [name, f"{n}×{n}", f"{mdp_voi:.0f}", f"{harvest.voi_total:.0f}", f"{clair:.0f}",
             f"{math.floor(100 * to_clair) / 100:.2f} {'✓' if to_clair >= 0.9 else '✗'}",  # 0.895: 0.89 ✗
             f"{100 * share:.1f} % {'✓' if share >= 0.99 else '✗'}",
             f"{100 * clairvoyant.events_collected / max(clairvoyant.events_generated, 1):.1f} %",
             most_collectable(unavoidable_misses(sc), harvest.events_generated),
             f"{median:.0f} vs {mdp_median:.0f} {'✓' if median < mdp_median else '✗'}"]
    if freshness:
        fresh = run_planner(sc, "freshness", RUNS, 0)[0]
        cells += [f"{fresh.voi_total / clair:.2f}",
                  f"{100 * fresh.events_collected / max(fresh.events_generated, 1):.1f} %"]
    if informed:
        cells.append(f"{informed_once(sc).voi_total / clair:.2f}")
    return "| " + " | ".join(cells) + " |"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_cell_arguments(ap, "harvest")
    ap.add_argument("--no-freshness", action="store_true", help="leave out freshness's columns (faster)")
    ap.add_argument("--informed", action="store_true",
                    help="add informed / clairvoyant: the same planning, knowing only the present")
    args = ap.parse_args(argv)
    p, cells = chosen_cells(ap, args)
    head = ["dataset", "grid", "MDP VoI", f"{p} VoI", "clairvoyant VoI", f"{p} / clairvoyant (≥ 0.9)",
            f"{p} collected (≥ 99 %)", "clairvoyant collected", "any flight collects",
            "median delay vs MDP min (lower)"]
    if not args.no_freshness:
        head += ["freshness / clairvoyant", "freshness collected"]
    if args.informed:
        head.append("informed / clairvoyant")
    print("| " + " | ".join(head) + " |")
    print("|---|---|" + "---:|" * (len(head) - 2))
    for name, n in cells:
        print(row(name, n, not args.no_freshness, p, args.informed), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
