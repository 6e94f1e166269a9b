"""The planning tables of docs/planning.md: planners against the clairvoyant, the exact optimum and
the upper bounds, on every dataset × grid.

Full size (the datasets' missions: 700 h of the real buffalo and coati tracks with aligned
starts, 70 h zebra, 200 h tortoise): each planner (mean over --runs), the clairvoyant, the
relaxation bound (`sim.relaxation`) and A × events, with each flight's collected share and
median delay. Window (the first --window-hours of the same mission, where the exact optimum is
solvable): the same planners, the clairvoyant and the optimum (`sim.optimum`), with the size of
the instance solved.

    python tools/planning_table.py --out planning/                  # runs everything
    python tools/planning_table.py --out planning/ --render         # re-renders the kept JSON
    python tools/planning_table.py --planners mdp,freshness,NEW      # another planner's column
    python tools/planning_table.py --out planning/ --add harvest     # fly one more into the kept JSON
    python tools/planning_table.py --out planning/ --readme harvest  # the README's compact table

`--add` flies only the named planners (full size and window) into each kept cell, leaving its
other rows (the optimum, the bounds, the clairvoyant) as they are: they do not depend on it, and
take 1-2 minutes a cell. `--readme NAME` prints, from the kept JSON, one line per dataset × grid:
MDP, NAME, the clairvoyant and the relaxation bound at full size, NAME's collected share, its
median delay against MDP's, and over the first hours NAME against the exact optimum.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tools.shared_data import DATASETS  # noqa: E402
from uavmon.atomic import write_text  # noqa: E402
from uavmon.planners import parse_planner_list  # noqa: E402
from uavmon.sim.batch import run_planner  # noqa: E402
from uavmon.sim.optimum import TooLarge  # noqa: E402
from uavmon.sim.references import (  # noqa: E402
    clairvoyant_summary,
    optimum_summary,
    relaxation_summary,
    voi_bound,
)
from uavmon.sim.scenario import Scenario, prepare_scenario  # noqa: E402
from uavmon.sim.scenario_options import ScenarioOptions, scenario_from_tracks  # noqa: E402
from uavmon.sim.summary import summarise  # noqa: E402

GRIDS = (4, 5, 8)
REAL = ("buffalo", "coati")


def options(name: str, grid: int) -> ScenarioOptions:
    """The README's setting per dataset (as tools/beyond_paper.py runs it)."""
    if name in REAL:
        return ScenarioOptions(dataset=str(DATASETS / f"{name}.csv"), rows=grid, cols=grid, hours=700.0,
                               align_starts=True)
    return ScenarioOptions(dataset=name, rows=grid, cols=grid)


def flights(scenario: Scenario, planners: list[str], runs: int) -> dict[str, dict]:
    """Each planner's result object and the clairvoyant's (one run: it draws nothing)."""
    out = {name: summarise(name, run_planner(scenario, name, runs, 0), {}) for name in planners}
    out["clairvoyant"] = clairvoyant_summary(scenario, 1, 0, {})[0]
    return out


def brief(result: dict) -> dict:
    """What the tables show of a result object."""
    got = result.get("collected_fraction")
    return {"voi": result["voi_total"]["mean"], "voi_std": result["voi_total"]["std"],
            "collected": None if got is None else got["mean"],
            "median_delay": result["delay_minutes"]["median"], "solved": result.get("solved")}


def scenarios(name: str, grid: int, window_h: float) -> tuple[Scenario, Scenario]:
    """The full-size mission and its first `window_h` hours."""
    opts = options(name, grid)
    full = scenario_from_tracks(opts, opts.tracks_source().load())
    return full, prepare_scenario(full.tracks, full.params, window_h, label=full.label)


def bounds(cell: dict, full: Scenario, window: Scenario) -> None:
    """The relaxation bound of both instances, aimed at the best VoI flown (or solved) there."""
    for part, world in (("full", full), ("window", window)):
        rows = cell[part]
        best = max(r["voi"] for k, r in rows.items() if k not in ("relaxation", "bound") and r["voi"])
        rows["relaxation"] = brief(relaxation_summary(world, {}, lower=best))


def measure(name: str, grid: int, planners: list[str], runs: int, window_h: float) -> dict:
    full, window = scenarios(name, grid, window_h)
    t0 = time.perf_counter()
    rows = {k: brief(v) for k, v in flights(full, planners, runs).items()}
    rows["bound"] = {"voi": voi_bound(full)}
    win_rows = {k: brief(v) for k, v in flights(window, planners, runs).items()}
    try:
        win_rows["optimum"] = brief(optimum_summary(window, {})[0])
    except TooLarge as exc:
        win_rows["optimum"] = {"voi": None, "refused": str(exc)}
    cell = {"dataset": name, "grid": grid, "hours": full.horizon_s / 3600.0, "window_hours": window_h,
            "events": int((full.events.t_s <= full.horizon_s).sum()),
            "window_events": int((window.events.t_s <= window.horizon_s).sum()),
            "full": rows, "window": win_rows}
    bounds(cell, full, window)
    cell["seconds"] = round(time.perf_counter() - t0, 1)
    return cell


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def _min(x: float | None) -> str:
    return "–" if x is None else f"{x:.0f}"


def _bound_cell(row: dict | None) -> str:
    """A relaxation bound, marked † when it is the per-round one."""
    if row is None:
        return "–"
    return f"{row['voi']:.0f}" + ("†" if (row.get("solved") or {}).get("method") == "rounds" else "")


def render(cells: list[dict], planners: list[str]) -> str:
    flown = [*planners, "clairvoyant"]
    head = ["dataset", "grid", "events", *flown, "upper bound", "A × events", "clairvoyant / bound",
            *(f"{p} collected" for p in flown), *(f"{p} median delay" for p in flown)]
    lines = ["**Full size** (VoI; collected share; median delay in minutes; † the per-round relaxation)", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * 3 + "---:|" * (len(head) - 3)]
    for c in cells:
        f = c["full"]
        row = [c["dataset"], f"{c['grid']}×{c['grid']}", str(c["events"]),
               *(f"{f[p]['voi']:.0f}" for p in flown), _bound_cell(f["relaxation"]),
               f"{f['bound']['voi']:.0f}", f"{f['clairvoyant']['voi'] / f['relaxation']['voi']:.2f}",
               *(_pct(f[p]["collected"]) for p in flown), *(_min(f[p]["median_delay"]) for p in flown)]
        lines.append("| " + " | ".join(row) + " |")
    head = ["dataset", "grid", "window", "events", *flown, "optimum (exact)", "upper bound",
            *(f"{p} / optimum" for p in flown), "states"]
    lines += ["", "**First hours, where the optimum is exact** (VoI over the window)", "",
              "| " + " | ".join(head) + " |", "|" + "---|" * 3 + "---:|" * (len(head) - 3)]
    for c in cells:
        w = c["window"]
        opt = w["optimum"]["voi"]
        ratios = ["–" if not opt else f"{w[p]['voi'] / opt:.2f}" for p in flown]
        states = "refused" if opt is None else str(w["optimum"]["solved"]["states"])
        row = [c["dataset"], f"{c['grid']}×{c['grid']}", f"{c['window_hours']:g} h", str(c["window_events"]),
               *(f"{w[p]['voi']:.0f}" for p in flown), "–" if opt is None else f"{opt:.0f}",
               _bound_cell(w.get("relaxation")), *ratios, states]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def add_planners(cell: dict, names: list[str], runs: int) -> None:
    """Fly `names` into a kept cell (full size and window), replacing their rows if present."""
    full, window = scenarios(cell["dataset"], cell["grid"], cell["window_hours"])
    for part, world in (("full", full), ("window", window)):
        for name in names:
            cell[part][name] = brief(summarise(name, run_planner(world, name, runs, 0), {}))


def render_readme(cells: list[dict], planner: str) -> str:
    """The README's table: one line per dataset × grid (≤ 16 lines with the header)."""
    head = ["dataset", "grid", "MDP", planner, "clairvoyant", "upper bound", f"{planner} collected",
            f"median delay {planner} / MDP (min)", f"first 12 h: {planner} / exact optimum"]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for c in cells:
        f, w = c["full"], c["window"]
        opt = w["optimum"]["voi"]
        window = "—" if not opt else f"{w[planner]['voi']:.0f} / {opt:.0f}"
        row = [c["dataset"], f"{c['grid']}×{c['grid']}", f"{f['mdp']['voi']:.0f}", f"{f[planner]['voi']:.0f}",
               f"{f['clairvoyant']['voi']:.0f}", _bound_cell(f["relaxation"]), _pct(f[planner]["collected"]),
               f"{_min(f[planner]['median_delay'])} / {_min(f['mdp']['median_delay'])}", window]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="folder for the JSON of each cell and table.md")
    ap.add_argument("--datasets", default="buffalo,coati,zebra,tortoise")
    ap.add_argument("--grids", default=",".join(map(str, GRIDS)))
    ap.add_argument("--planners", default="mdp,freshness", help="planner names (any registered)")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--window-hours", type=float, default=12.0)
    ap.add_argument("--render", action="store_true", help="only re-render the kept JSON")
    ap.add_argument("--bounds", action="store_true",
                    help="recompute only the relaxation bounds of the kept JSON")
    ap.add_argument("--add", metavar="PLANNERS", help="fly only these planners into the kept JSON")
    ap.add_argument("--readme", metavar="PLANNER", help="print the README's compact table for PLANNER")
    args = ap.parse_args(argv)
    planners = parse_planner_list(args.planners)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cells = []
    for name in args.datasets.split(","):
        for grid in (int(g) for g in args.grids.split(",")):
            path = out / f"{name}_{grid}x{grid}.json"
            if (args.readme or args.add or args.bounds or args.render) and not path.exists():
                print(f"planning_table: no kept cell {path} (run without --add/--bounds/--render/--readme "
                      f"first)", file=sys.stderr)
                return 2
            if args.readme:
                pass
            elif args.add:
                cell = json.loads(path.read_text())
                add_planners(cell, parse_planner_list(args.add), args.runs)
                write_text(path, json.dumps(cell, indent=1) + "\n")
            elif args.bounds:
                cell = json.loads(path.read_text())
                bounds(cell, *scenarios(name, grid, cell["window_hours"]))
                write_text(path, json.dumps(cell, indent=1) + "\n")
            elif not args.render:
                cell = measure(name, grid, planners, args.runs, args.window_hours)
                write_text(path, json.dumps(cell, indent=1) + "\n")
                print(f"{name} {grid}x{grid}: {cell['seconds']} s", file=sys.stderr, flush=True)
            cells.append(json.loads(path.read_text()))
    if args.readme:
        print(render_readme(cells, args.readme), end="")
        return 0
    for cell in cells:
        absent = [p for p in planners if p not in cell["full"] or p not in cell["window"]]
        if absent:
            where = f"{cell['dataset']} {cell['grid']}x{cell['grid']}"
            print(f"planning_table: {where} has no {', '.join(absent)} "
                  f"(fly it in with --add, or name the flown ones with --planners)", file=sys.stderr)
            return 2
    table = render(cells, planners)
    write_text(out / "table.md", table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
