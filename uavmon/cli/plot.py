"""`uavmon plot TABLE`: the paper's parameter figures from a sweep's tables.

TABLE is a sweep directory or its `runs.csv`/`runs.parquet`; the cumulative-VoI table
(`voi_curve.csv`/`.parquet`) is read from beside it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uavmon.errors import BadInput

IMAGE_FORMATS = ("png", "svg", "pdf")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plot", help="draw a sweep's figures (impact of each swept parameter on VoI by time)",
        description="Draw the paper's parameter figures from a sweep: for each dataset, swept parameter "
        "and planner, the cumulative VoI by simulation time for each value, and the final VoI against it.")
    p.add_argument("table", metavar="TABLE", help="a sweep directory, or its runs.csv / runs.parquet")
    p.add_argument("--out", metavar="DIR", help="where to write the figures (default: plots/ beside TABLE)")
    p.add_argument("--format", default="png,svg", metavar="LIST",
                   help=f"image formats, comma-separated ({', '.join(IMAGE_FORMATS)}; default: png,svg)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    runs_path = _runs_table(Path(args.table))
    formats = _formats(args.format)
    out = Path(args.out) if args.out else runs_path.parent / "plots"
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out: {str(out)!r} exists and is not a directory")
    written = plot_tables(runs_path, out, formats)
    if not written:
        raise BadInput(f"{runs_path}: no parameter takes more than one value on any dataset; nothing to plot")
    for path in written:
        print(path)
    return 0


def plot_sweep_dir(directory: Path, out: Path) -> list[Path]:
    """The figures of a sweep directory as PNG and SVG (none when nothing was swept)."""
    return plot_tables(_runs_table(directory), out, ("png", "svg"))


def plot_tables(runs_path: Path, out: Path, formats: tuple[str, ...]) -> list[Path]:
    from uavmon.sweep.figures import write_sweep_figures
    from uavmon.sweep.tables import CURVE_COLUMNS, RUN_COLUMNS, read_table

    runs = read_table(runs_path, RUN_COLUMNS)
    if not runs["cell"]:
        raise BadInput(f"{runs_path}: the table has no runs yet")
    curves_path = runs_path.with_name("voi_curve" + runs_path.suffix)
    if not curves_path.is_file():
        raise BadInput(f"{runs_path}: no {curves_path.name} beside it (the cumulative VoI of each run)")
    return write_sweep_figures(runs, read_table(curves_path, CURVE_COLUMNS), out, formats)


def _runs_table(path: Path) -> Path:
    if path.is_dir():
        for name in ("runs.csv", "runs.parquet"):
            if (path / name).is_file():
                return path / name
        raise BadInput(f"{path}: no runs.csv or runs.parquet in this directory")
    if not path.is_file():
        raise BadInput(f"{path}: no such file or directory")
    if path.suffix not in (".csv", ".parquet"):
        raise BadInput(f"{path}: expected a .csv or .parquet table, or a sweep directory")
    return path


def _formats(text: str) -> tuple[str, ...]:
    formats = tuple(f.strip().lower() for f in text.split(",") if f.strip())
    bad = [f for f in formats if f not in IMAGE_FORMATS]
    if not formats or bad:
        raise BadInput(f"--format: expected a list of {', '.join(IMAGE_FORMATS)}, got {text!r}")
    return formats
