"""Print a `uavmon simulate --json` result file as the Markdown table used in docs/results.md.

    python tools/results_markdown.py OUT.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def markdown(results: list[dict]) -> str:
    rows = ["| planner | VoI (mean ± std) | collected / generated | delay median [q1, q3] min | "
            "delay mean min | encounters (mean ± std) |",
            "|---|---:|---:|---:|---:|---:|"]
    for r in results:
        d = r["delay_minutes"]
        delay = "–" if d["median"] is None else f"{d['median']:.0f} [{d['q1']:.0f}, {d['q3']:.0f}]"
        mean_delay = "–" if d["mean"] is None else f"{d['mean']:.0f}"
        collected = f"{r['events_collected']['mean']:.0f} / {r['events_generated']}"
        enc = r["encounters"]
        encounters = "–" if enc is None else f"{enc['mean']:.1f} ± {enc['std']:.1f}"
        name = f"*{r['planner']} (reference)*" if r.get("reference") else r["planner"]
        rows.append(f"| {name} | {r['voi_total']['mean']:.0f} ± {r['voi_total']['std']:.0f} | "
                    f"{collected} | {delay} | {mean_delay} | {encounters} |")
    return "\n".join(rows)


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    print(markdown(json.loads(Path(argv[0]).read_text(encoding="utf-8"))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
