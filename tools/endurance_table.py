"""docs/endurance.md's table: what a real battery costs each planner.

Every planner (the paper's four and freshness) on the paper's `unlimited` UAV, the 2-h
`fixed-wing` and the 30-min `quad`, on buffalo (aligned starts, 700 h) and zebra (70 h), a
4x4 grid over 100 km and over 10 km. Each block comes from one `uavmon simulate` command
(printed as it runs and listed under the tables; its JSON is kept in --out); a vehicle that
cannot reach the farthest cell gets simulate's one-line refusal in its row instead. One more
row per battery: freshness flown behind the plain safety layer (its own return planning
switched off, `sim.batch.vehicle_metrics(own_returns=False)`), the same runs.

    python tools/endurance_table.py --out endurance/            # runs everything
    python tools/endurance_table.py --out endurance/ --render   # only re-renders the kept JSON
    python tools/endurance_table.py --spot-checks               # own returns vs the plain layer
    python tools/endurance_table.py --out endurance/ --readme   # the README's compact table

`--spot-checks` prints freshness with its own returns against freshness behind the plain layer
on scenarios beyond the table (other datasets, seeds and areas; one run each: freshness draws
no random numbers).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tools.beyond_paper import dataset_args, shown  # noqa: E402
from tools.shared_data import DATASETS  # noqa: E402

PLANNERS = "all,freshness"
VEHICLES = ("unlimited", "fixed-wing", "quad")
AREAS_KM = (100, 10)
PLAIN = "freshness, plain safety layer"


def stem(name: str, area: int, vehicle: str) -> str:
    return f"{name}_{area}km_{vehicle}"


def command(name: str, area: int, vehicle: str, runs: int, out: Path) -> list[str]:
    return ["simulate", *dataset_args(name), "--grid", "4", "--area-km", str(area), "--vehicle", vehicle,
            "--planner", PLANNERS, "--runs", str(runs),
            "--json", str(out / f"{stem(name, area, vehicle)}.json")]


SPOT_CHECKS = (  # simulate's scenario options, beyond the table's
    ["--dataset", "zebra", "--seed", "1", "--area-km", "10"],
    ["--dataset", "zebra", "--seed", "2", "--area-km", "6"],
    ["--dataset", "tortoise", "--hours", "100", "--area-km", "10"],
    ["--dataset", str(DATASETS / "coati.csv"), "--align-starts", "--hours", "300", "--area-km", "5"],
    ["--dataset", str(DATASETS / "buffalo.csv"), "--align-starts", "--hours", "200", "--area-km", "6"],
)


def freshness_runs(scenario_args: list[str], runs: int, own_returns: bool) -> tuple[list, dict]:
    """Freshness's runs on the scenario of simulate's `scenario_args`, and its parameters."""
    from uavmon.cli.main import build_parser
    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_seed, vehicle_metrics
    from uavmon.sim.scenario_options import build_scenario, scenario_options, scenario_parameters

    options = scenario_options(build_parser().parse_args(["simulate", *scenario_args]))
    scenario = build_scenario(options)
    metrics = [vehicle_metrics(scenario, make_planner("freshness", scenario.params), options.vehicle,
                               run_seed(options.seed, k), own_returns=own_returns) for k in range(runs)]
    return metrics, scenario_parameters(options, scenario)


def plain_layer(name: str, area: int, vehicle: str, runs: int) -> dict:
    """Freshness behind the plain safety layer, summarised like simulate's rows."""
    from uavmon.sim.summary import summarise

    metrics, parameters = freshness_runs(command(name, area, vehicle, runs, Path("."))[1:-2], runs, False)
    return summarise(PLAIN, metrics, parameters)


def spot_checks() -> str:
    """Own returns against the plain layer beyond the table, one line per scenario and vehicle."""
    rows = ["| scenario | vehicle | VoI, own returns | VoI, plain layer | own / plain |",
            "|---|---|---:|---:|---:|"]
    for args in SPOT_CHECKS:
        for vehicle in VEHICLES[1:]:
            full = [*args, "--vehicle", vehicle]
            own, plain = (freshness_runs(full, 1, flag)[0][0].voi_total for flag in (True, False))
            rows.append(f"| {shown(args)[len('uavmon '):]} | {vehicle} | {own:.0f} | {plain:.0f} | "
                        f"{own / plain:.3f} |")
            print(rows[-1], file=sys.stderr, flush=True)
    return "\n".join(rows)


def run_all(names: list[str], runs: int, out: Path) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))
    out.mkdir(parents=True, exist_ok=True)
    for name in names:
        for area in AREAS_KM:
            for vehicle in VEHICLES:
                cmd = command(name, area, vehicle, runs, out)
                t0 = time.perf_counter()
                done = subprocess.run([sys.executable, "-m", "uavmon", *cmd], cwd=REPO_ROOT, env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                base = out / stem(name, area, vehicle)
                if done.returncode == 2:
                    base.with_suffix(".refused").write_text(done.stderr.strip() + "\n", encoding="utf-8")
                elif done.returncode != 0:
                    raise SystemExit(f"{shown(cmd)} failed:\n{done.stderr}")
                elif vehicle != "unlimited":
                    plain = plain_layer(name, area, vehicle, runs)
                    base.with_suffix(".plain.json").write_text(json.dumps(plain) + "\n", encoding="utf-8")
                print(f"{shown(cmd)}  ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)


def _figures(r: dict) -> tuple[float, str, str, str, str]:
    """(VoI, collected, median delay in minutes, flights, hours on the ground) of a row."""
    d = r["delay_minutes"]["median"]
    return (r["voi_total"]["mean"], f"{100 * r['collected_fraction']['mean']:.1f} %",
            "–" if d is None else f"{d:.0f}",
            f"{r['flights']['mean']:.0f}" if "flights" in r else "1",
            f"{r['ground_hours']['mean']:.0f}" if "ground_hours" in r else "0")


def _row(label: str, vehicle: str, r: dict, unlimited: dict | None) -> str:
    voi, collected, delay, flights, ground = _figures(r)
    share = f"{voi / unlimited['voi_total']['mean']:.2f}" if unlimited else "–"
    return (f"| {label} | {vehicle} | {voi:.0f} ± {r['voi_total']['std']:.0f} | {share} | "
            f"{collected} | {delay} | {flights} | {ground} |")


def block(name: str, area: int, out: Path) -> list[str]:
    rows = [f"**{name}, 4×4 over {area} km**", "",
            "| planner | vehicle | VoI (mean ± std) | × unlimited | collected | median delay min | flights | "
            "hours on the ground |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    results = {}
    for vehicle in VEHICLES:
        base = out / stem(name, area, vehicle)
        refused = base.with_suffix(".refused")
        results[vehicle] = None if refused.exists() else json.loads(base.with_suffix(".json").read_text())
    unlimited = {r["planner"]: r for r in results["unlimited"] or []}
    refusals = []
    for planner in [r["planner"] for r in results["unlimited"] or []]:
        for vehicle in VEHICLES:
            if results[vehicle] is None:
                continue
            r = next(x for x in results[vehicle] if x["planner"] == planner)
            label = f"**{planner}**" if planner == "freshness" else planner
            rows.append(_row(label, vehicle, r, unlimited.get(planner) if vehicle != "unlimited" else None))
    for vehicle in VEHICLES[1:]:
        plain = out / f"{stem(name, area, vehicle)}.plain.json"
        if plain.exists():
            plain_result = json.loads(plain.read_text())
            rows.append(_row(f"*{PLAIN}*", vehicle, plain_result, unlimited.get("freshness")))
        refused = out / f"{stem(name, area, vehicle)}.refused"
        if refused.exists():
            refusals.append(f"- {vehicle}: `{refused.read_text().strip().removeprefix('uavmon: error: ')}`")
    return [*rows, "", *refusals, ""] if refusals else [*rows, ""]


def _results(name: str, area: int, vehicle: str, out: Path) -> dict[str, dict] | None:
    """The kept rows of one block, by planner (the plain layer's as PLAIN); None if refused."""
    base = out / stem(name, area, vehicle)
    if base.with_suffix(".refused").exists():
        return None
    rows = {r["planner"]: r for r in json.loads(base.with_suffix(".json").read_text())}
    plain = base.with_suffix(".plain.json")
    if plain.exists():
        rows[PLAIN] = json.loads(plain.read_text())
    return rows


def _cell(r: dict, unlimited: dict | None) -> str:
    voi, collected, delay, flights, ground = _figures(r)
    share = f" ({voi / unlimited['voi_total']['mean']:.2f})" if unlimited else ""
    minutes = delay if delay == "–" else f"{delay} min"
    return f"{voi:.0f}{share} · {collected} · {minutes} · {flights} · {ground} h"


def readme(names: list[str], out: Path, area: int = 10) -> str:
    """One row per planner and vehicle, one column per dataset, on the `area`-km network."""
    header = " | ".join(names)
    lines = [f"| planner | vehicle | {header} |", "|---|---|" + "---|" * len(names)]
    blocks = {(n, v): _results(n, area, v, out) for n in names for v in VEHICLES}
    planners = list(blocks[(names[0], "unlimited")])
    for planner in [*planners, PLAIN]:
        for vehicle in VEHICLES:
            cells = []
            for n in names:
                rows = blocks[(n, vehicle)]
                if rows is None or planner not in rows:
                    break
                unlimited = blocks[(n, "unlimited")].get("freshness" if planner == PLAIN else planner)
                cells.append(_cell(rows[planner], unlimited if vehicle != "unlimited" else None))
            else:
                label = f"*{planner}*" if planner == PLAIN else planner
                lines.append(f"| {label} | {vehicle} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def render(names: list[str], runs: int, out: Path) -> str:
    lines: list[str] = []
    for name in names:
        for area in AREAS_KM:
            lines += block(name, area, out)
    lines += ["Commands (each writes the JSON its rows come from; the plain-layer rows are made by "
              "`tools/endurance_table.py` itself):", "", "```"]
    lines += [shown(command(n, a, v, runs, Path("endurance")))
              for n in names for a in AREAS_KM for v in VEHICLES]
    return "\n".join([*lines, "```"])


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("endurance"), help="folder for the JSON results")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--datasets", default="buffalo,zebra")
    ap.add_argument("--render", action="store_true", help="only render the JSON already in --out")
    ap.add_argument("--spot-checks", action="store_true", help="only the own-returns spot checks")
    ap.add_argument("--readme", action="store_true", help="only the README's compact table of the kept JSON")
    args = ap.parse_args(argv)
    if args.spot_checks:
        print(spot_checks())
        return 0
    names = args.datasets.split(",")
    if args.readme:
        print(readme(names, args.out))
        return 0
    if not args.render:
        run_all(names, args.runs, args.out)
    print(render(names, args.runs, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
