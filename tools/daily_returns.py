"""Do animals come back to a cell at the same hour the next day? Foresight a planner could learn.

The clairvoyant's edge over a planner that knows every head's contents now (the informed
reference, docs/planning-rendezvous.md) is foresight: where the animals will be. The one piece
of it a visits-only planner has today is the stay (one sighting per Δt while an animal stays).
This measures another candidate, daily routine, from the event table of each dataset × grid:
for every cell and hour of the mission, was there a sighting? Then
- the share of cell-hours with one (`base`);
- the chance of one given one in the same cell 1, 12 and 24 h before: persistence shows at
  1 h, a daily routine as 24 h well above 12 h;
- arrivals: an hour with a sighting after `quiet` hours without, their chance per quiet
  cell-hour, and that chance when the cell had a sighting 24 h before (the lift is what
  remembering yesterday's arrivals would buy).

    python tools/daily_returns.py
    python tools/daily_returns.py --datasets coati --grids 5,8
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

DAY_H = 24


def active_hours(cells, times_s, n_cells: int, hours: int):
    """(n_cells, hours) booleans: a sighting in that cell within that hour."""
    import numpy as np

    cells, times_s = np.asarray(cells), np.asarray(times_s, dtype=float)
    hour = (times_s // 3600.0).astype(np.int64)
    keep = (hour >= 0) & (hour < hours)
    out = np.zeros((n_cells, hours), dtype=bool)
    out[cells[keep], hour[keep]] = True
    return out


def recurrence(active, quiet: int = 3) -> dict[str, float]:
    """The shares described in the module docstring, from `active_hours`."""
    import numpy as np

    def given(lag: int) -> float:
        now, before = active[:, lag:], active[:, :-lag]
        return float((now & before).sum() / max(before.sum(), 1))

    start = max(DAY_H, quiet)
    calm = np.ones_like(active[:, start:])
    for k in range(1, quiet + 1):
        calm &= ~active[:, start - k:active.shape[1] - k]
    arrivals = active[:, start:] & calm
    yesterday = active[:, start - DAY_H:active.shape[1] - DAY_H]
    return {"base": float(active.mean()), "after 1 h": given(1), "after 12 h": given(12),
            "after 24 h": given(DAY_H),
            "arrival": float(arrivals.sum() / max(calm.sum(), 1)),
            "arrival after one 24 h before": float((arrivals & yesterday).sum()
                                                   / max((calm & yesterday).sum(), 1))}


def main(argv: list[str]) -> int:
    from tools.harvest_table import add_cell_arguments, chosen_cells, scenario_of

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_cell_arguments(ap, None)
    ap.add_argument("--quiet", type=int, default=3, help="hours without a sighting before an arrival")
    args = ap.parse_args(argv)
    _, cells = chosen_cells(ap, args)
    if args.quiet < 1:
        ap.error(f"--quiet must be at least 1 hour, got {args.quiet}")
    head = ["dataset", "grid", "cell-hours with a sighting", "after 1 h", "after 12 h", "after 24 h",
            "arrival", "arrival, one 24 h before (lift)"]
    print("| " + " | ".join(head) + " |")
    print("|---|---|" + "---:|" * (len(head) - 2))
    for name, n in cells:
        sc = scenario_of(name, n)
        hours = int(sc.horizon_s // 3600)
        r = recurrence(active_hours(sc.events.cell, sc.events.t_s, n * n, hours), args.quiet)
        lift = r["arrival after one 24 h before"] / max(r["arrival"], 1e-12)
        print(f"| {name} | {n}×{n} | {r['base']:.3f} | {r['after 1 h']:.2f} | {r['after 12 h']:.2f} | "
              f"{r['after 24 h']:.2f} | {r['arrival']:.3f} | "
              f"{r['arrival after one 24 h before']:.3f} ({lift:.0f}×) |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
