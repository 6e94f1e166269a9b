"""The "Beyond the paper" tables of docs/results.md: every planner and both references, on the real
buffalo and coati tracks and the two synthetic datasets, on 4x4, 5x5 and 8x8 grids.

Each cell of the tables comes from one `uavmon simulate` command (printed as it runs, and
listed in docs/results.md), whose JSON is kept in --out:

    python tools/beyond_paper.py --out beyond/            # runs everything (~15 min, 1 core)
    python tools/beyond_paper.py --out beyond/ --render   # only re-renders the kept JSON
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

from tools.shared_data import DATASETS  # noqa: E402

PLANNERS = "all,freshness"
REFERENCE_ROWS = {"bound": "*bound A × events*", "clairvoyant": "*clairvoyant (cheats)*",
                  "informed": "*informed (cheats: knows the present)*",
                  "relaxation": "*upper bound (relaxation)*", "optimum": "*optimum (exact)*"}
GRIDS = (4, 5, 8)


def dataset_args(name: str) -> list[str]:
    """The paper's setting per dataset: real tracks with aligned starts over 700 h, the
    synthetic ones over their default spans (70 h zebra, 200 h tortoise)."""
    if name in ("buffalo", "coati"):
        return ["--dataset", str(DATASETS / f"{name}.csv"), "--align-starts", "--hours", "700"]
    return ["--dataset", name]


def command(name: str, grid: int, runs: int, out: Path) -> list[str]:
    return ["simulate", *dataset_args(name), "--grid", str(grid), "--planner", PLANNERS, "--runs", str(runs),
            "--with-references", "--json", str(out / f"{name}_{grid}x{grid}.json")]


def shown(cmd: list[str]) -> str:
    """The command as a user types it (the shared datasets by their relative path)."""
    text = " ".join(["uavmon", *cmd])
    return text.replace(str(DATASETS), "../shared/datasets")


def run_all(names: list[str], grids: list[int], runs: int, out: Path) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))
    out.mkdir(parents=True, exist_ok=True)
    for name in names:
        for grid in grids:
            cmd = command(name, grid, runs, out)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "uavmon", *cmd], cwd=REPO_ROOT, env=env, check=True,
                           stdout=subprocess.DEVNULL)
            print(f"{shown(cmd)}  ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)


def _delay(r: dict) -> tuple[str, str]:
    d = r["delay_minutes"]
    return ("–", "–") if d["median"] is None else (f"{d['median']:.0f}", f"{d['q3']:.0f}")


def table(name: str, grid: int, results: list[dict]) -> list[str]:
    mdp = next(r for r in results if r["planner"] == "mdp")
    rows = [f"**{name}, {grid}×{grid}** ({results[0]['events_generated']} events)", "",
            "| planner | VoI (mean ± std) | × MDP | collected | delay median / q3 min | encounters |",
            "|---|---:|---:|---:|---:|---:|"]
    for r in results:
        label = r["planner"]
        if r.get("reference"):
            label = REFERENCE_ROWS.get(label, f"*{label}*")
        elif label == "freshness":
            label = "**freshness**"
        median, q3 = _delay(r)
        enc = r["encounters"]
        encounters = "–" if enc is None else f"{enc['mean']:.1f} ± {enc['std']:.1f}"
        share = r["collected_fraction"]
        collected = "–" if share is None else f"{100 * share['mean']:.1f} %"
        rows.append(f"| {label} | {r['voi_total']['mean']:.0f} ± {r['voi_total']['std']:.0f} | "
                    f"{r['voi_total']['mean'] / mdp['voi_total']['mean']:.2f} | "
                    f"{collected} | {median} / {q3} | {encounters} |")
    return [*rows, ""]


def verdicts(entries: list[tuple[str, int, list[dict]]]) -> list[str]:
    """One line per scenario: the three targets against the paper's MDP."""
    rows = ["| dataset | grid | VoI × MDP (≥ 1.30) | collected (≥ 99 %) | median delay vs MDP (lower) |",
            "|---|---|---:|---:|---:|"]
    for name, grid, results in entries:
        by = {r["planner"]: r for r in results}
        fresh, mdp = by["freshness"], by["mdp"]
        ratio = fresh["voi_total"]["mean"] / mdp["voi_total"]["mean"]
        share = 100 * fresh["collected_fraction"]["mean"]
        fm, mm = fresh["delay_minutes"]["median"], mdp["delay_minutes"]["median"]
        rows.append(f"| {name} | {grid}×{grid} | {ratio:.2f} {'✓' if ratio >= 1.3 else '✗'} | "
                    f"{share:.1f} % {'✓' if share >= 99.0 else '✗'} | "
                    f"{fm:.0f} vs {mm:.0f} {'✓' if fm < mm else '✗'} |")
    return rows


def render(names: list[str], grids: list[int], runs: int, out: Path) -> str:
    entries = []
    for name in names:
        for grid in grids:
            path = out / f"{name}_{grid}x{grid}.json"
            entries.append((name, grid, json.loads(path.read_text(encoding="utf-8"))))
    lines = [*verdicts(entries), ""]
    for name, grid, results in entries:
        lines += table(name, grid, results)
    lines += ["Commands (each writes the JSON its table was made from):", "", "```"]
    lines += [shown(command(name, grid, runs, Path("beyond"))) for name in names for grid in grids]
    lines += ["```"]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("beyond"), help="folder for the JSON results")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--datasets", default="buffalo,coati,zebra,tortoise")
    ap.add_argument("--grids", default=",".join(map(str, GRIDS)))
    ap.add_argument("--render", action="store_true", help="only render the JSON already in --out")
    args = ap.parse_args(argv)
    names = args.datasets.split(",")
    grids = [int(g) for g in args.grids.split(",")]
    if not args.render:
        run_all(names, grids, args.runs, args.out)
    print(render(names, grids, args.runs, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
