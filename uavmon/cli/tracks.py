"""`uavmon tracks DATASET`: what a dataset holds, per animal, and how its animals move.

DATASET is `zebra`, `tortoise` (optionally `zebra:animals=N,days=D,interval=MIN`) or a
Movebank CSV. Prints one row per animal (fixes, time span, median fix interval, bounding
box in km) and the step statistics of the whole dataset in real metres; `--json` prints
the same as one JSON object. `--export OUT.csv` writes the fixes as a Movebank CSV (`.gz`
compresses), so built-in data can be inspected in a user's own GIS or Movebank tools.
"""

from __future__ import annotations

import argparse
import json
import math
import sys


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "tracks", help="summarise a dataset (built-in or Movebank CSV) and export it as CSV",
        description=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dataset", metavar="DATASET",
                        help="zebra, tortoise (zebra:animals=N,days=D,interval=MIN) or a Movebank CSV")
    parser.add_argument("--export", metavar="OUT.csv", help="write the fixes as a Movebank CSV")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--seed", type=int, default=0, help="seed of a built-in generator (default 0)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uavmon.atomic import check_output_file
    from uavmon.errors import OperationFailed
    from uavmon.traces import load_raw, write_movebank
    from uavmon.traces.stats import animal_summaries, step_stats

    if args.export:
        check_output_file(args.export, "--export")
    raw = load_raw(args.dataset, seed=args.seed)
    summary = {
        "dataset": args.dataset,
        "source": raw.source,
        "animals": [{**a.as_dict(), "first_utc": _utc(a.first_s), "last_utc": _utc(a.last_s)}
                    for a in animal_summaries(raw)],
        "total": step_stats(raw).__dict__,
        "skipped": dict(raw.skipped),
    }
    if args.export:
        try:
            write_movebank(raw, args.export)
        except OSError as exc:
            raise OperationFailed(f"cannot write {args.export}: {exc.strerror or exc}") from None
    if args.json:
        json.dump(_json_safe(summary), sys.stdout, indent=2)
        print()
    else:
        print(_table(summary))
    if args.export:
        print(f"wrote {raw.n_fixes} fixes of {raw.n_animals} animals to {args.export}", file=sys.stderr)
    return 0


def _json_safe(value: object) -> object:
    """NaN (a statistic with nothing to measure) becomes null; JSON has no NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def _utc(seconds: float) -> str:
    from datetime import datetime, timezone

    return datetime.fromtimestamp(seconds, tz=timezone.utc).strftime("%Y-%m-%d %H:%M")


def _number(value: float, digits: int = 0) -> str:
    return "-" if not math.isfinite(value) else f"{value:,.{digits}f}"


def _table(summary: dict) -> str:
    """The per-animal table, the dataset's step statistics and what was skipped."""
    header = ("animal", "fixes", "first (UTC)", "last (UTC)", "days", "interval min", "bbox E-W x N-S km",
              "step median / p90 m")
    rows = [(a["name"], f"{a['steps']['fixes']:,}", a["first_utc"], a["last_utc"],
             f"{(a['last_s'] - a['first_s']) / 86400:.1f}", _number(a["steps"]["median_interval_min"], 1),
             f"{a['bbox_ew_km']:.2f} x {a['bbox_ns_km']:.2f}",
             f"{_number(a['steps']['step_median_m'])} / {_number(a['steps']['step_p90_m'])}")
            for a in summary["animals"]]
    widths = [max(len(str(r[i])) for r in (header, *rows)) for i in range(len(header))]
    lines = [f"{summary['source']}"]
    for row in (header, *rows):
        lines.append("  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                               for i, (c, w) in enumerate(zip(row, widths, strict=True))))
    t = summary["total"]
    share = t["within_1km_1h_share"]
    lines.append(
        f"steps per fix: median {_number(t['step_median_m'])} m, 90th percentile "
        f"{_number(t['step_p90_m'])} m; within 1 km of the position 1 h earlier: "
        f"{'-' if not math.isfinite(share) else f'{100 * share:.1f} %'} of fixes "
        f"(median distance from it {_number(t['displacement_1h_median_m'])} m)")
    skipped = summary["skipped"]
    lines.append("skipped rows: " + (", ".join(f"{n:,} {reason}" for reason, n in skipped.items())
                                      if skipped else "none"))
    return "\n".join(lines)
