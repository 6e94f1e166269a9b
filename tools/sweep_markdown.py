"""Print a `uavmon sweep` runs table as the two Markdown tables of docs/results.md, "Sweeps".

    python tools/sweep_markdown.py sweeps/paper/runs.csv
    python tools/sweep_markdown.py RUNS.csv --grid-at 5x5 --epsilon-at 0.4   # other cuts

From the paper's sweep (ε × grid, see docs/results.md): total VoI, mean ± std over runs, one
row per dataset, against ε at the 4×4 grid and against the grid at ε = 0.2; the best value
of each row in bold. A dataset given as a path is named by its file's stem (buffalo.csv →
buffalo). Only the runs of one planner are expected (the sweep's default, mdp).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

GRID_AT = "4x4"
EPSILON_AT = 0.2


def dataset_name(dataset: str) -> str:
    """`zebra` stays `zebra`; `../shared/datasets/buffalo.csv@hours=700` becomes `buffalo`."""
    return Path(dataset.split("@", 1)[0]).stem if "/" in dataset or dataset.endswith(".csv") else dataset


def read_voi(path: Path) -> dict[tuple[str, str, float], list[float]]:
    """VoI totals of every run, keyed by (dataset, grid, epsilon)."""
    groups: dict[tuple[str, str, float], list[float]] = defaultdict(list)
    with path.open(newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            key = (dataset_name(row["dataset"]), row["grid"], float(row["epsilon"]))
            groups[key].append(float(row["voi_total"]))
    return groups


def _cell(values: list[float] | None) -> tuple[float, str]:
    if not values:
        return float("-inf"), "–"
    mean = statistics.fmean(values)
    std = statistics.stdev(values) if len(values) > 1 else 0.0
    return mean, f"{mean:.0f} ± {std:.0f}"


def table(groups: dict[tuple[str, str, float], list[float]], title: str, columns: list[str],
          key_of: Callable[[str, str], tuple[str, str, float]]) -> str:
    """One row per dataset (in order of first appearance), one column per swept value."""
    datasets = list(dict.fromkeys(d for d, _, _ in groups))
    lines = [f"| {title} | " + " | ".join(columns) + " |", "|---|" + "---:|" * len(columns)]
    for dataset in datasets:
        cells = [_cell(groups.get(key_of(dataset, column))) for column in columns]
        best = max(mean for mean, _ in cells)
        shown = [f"**{text}**" if mean == best else text for mean, text in cells]
        lines.append(f"| {dataset} | " + " | ".join(shown) + " |")
    return "\n".join(lines)


def _epsilon_label(epsilon: float) -> str:
    return f"{epsilon:g}"


def markdown(groups: dict[tuple[str, str, float], list[float]], grid_at: str = GRID_AT,
             epsilon_at: float = EPSILON_AT) -> str:
    """The ε table at `grid_at` and the grid table at `epsilon_at`."""
    epsilons = sorted({e for _, g, e in groups if g == grid_at})
    grids = sorted({g for _, g, e in groups if e == epsilon_at}, key=lambda g: tuple(map(int, g.split("x"))))
    by_epsilon = {_epsilon_label(e): e for e in epsilons}
    eps_table = table(groups, f"ε at {grid_at.replace('x', '×')}", list(by_epsilon),
                      lambda d, c: (d, grid_at, by_epsilon[c]))
    grid_table = table(groups, f"grid at ε = {epsilon_at:g}", [g.replace("x", "×") for g in grids],
                       lambda d, c: (d, c.replace("×", "x"), epsilon_at))
    return eps_table + "\n\n" + grid_table


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, help="a sweep's runs.csv")
    parser.add_argument("--grid-at", default=GRID_AT, help=f"the grid of the ε table (default {GRID_AT})")
    parser.add_argument("--epsilon-at", type=float, default=EPSILON_AT,
                        help=f"the ε of the grid table (default {EPSILON_AT:g})")
    args = parser.parse_args(argv)
    print(markdown(read_voi(args.runs), args.grid_at, args.epsilon_at))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
