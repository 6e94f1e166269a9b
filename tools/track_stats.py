"""Step and revisit statistics of the built-in and the real tracks, as a markdown table.

    python tools/track_stats.py            # zebra, tortoise, buffalo, coati

Real metres (no scaling into the network): median fix interval, median and 90th-percentile
step per fix, and the share of fixes within 1 km of the animal's position one hour earlier
(see `uavmon.traces.stats`). The table in docs/data.md comes from here.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tools.shared_data import DATASETS
from uavmon.traces import load_raw
from uavmon.traces.stats import step_stats

KINDS = {"zebra": "synthetic", "tortoise": "synthetic", "buffalo": "real (Kruger)", "coati": "real (BCI)"}


def table(datasets: dict[str, str]) -> str:
    lines = ["| dataset | kind | animals | fixes | median interval | median step | 90th pct step "
             "| within 1 km of 1 h earlier | median 1-h displacement |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name, spec in datasets.items():
        raw = load_raw(spec)
        s = step_stats(raw)
        lines.append(f"| {name} | {KINDS.get(name, '')} | {raw.n_animals} | {s.fixes:,} "
                     f"| {s.median_interval_min:.0f} min | {s.step_median_m:.0f} m | {s.step_p90_m:.0f} m "
                     f"| {100 * s.within_1km_1h_share:.1f} % | {s.displacement_1h_median_m:.0f} m |")
    return "\n".join(lines)


def main() -> int:
    datasets = {"zebra": "zebra", "tortoise": "tortoise",
                "buffalo": str(DATASETS / "buffalo.csv"), "coati": str(DATASETS / "coati.csv")}
    print(table(datasets))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
