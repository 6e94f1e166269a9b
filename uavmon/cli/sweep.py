"""`uavmon sweep`: the paper's parameter studies — every combination of the swept values on
every dataset, every planner, `--runs` seeds each — on local processes or a Dask cluster.

A run of a sweep is the run `uavmon simulate` makes for the same options, planner and seed;
each finished cell's `cells/<cell>.json` is byte for byte what `simulate --json` writes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from uavmon.cli.scenario_arguments import add_scenario_arguments
from uavmon.errors import BadInput, OperationFailed
from uavmon.option_values import positive_float, positive_int
from uavmon.sweep.values import FLAGS, SWEEPABLE

EXIT_INTERRUPTED = 130
SUMMARY_ROWS = 400


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep", help="run the planners over the cross product of parameter values (local or Dask)",
        description="Sweep simulate's options: the cross product of the --param values on every --dataset, "
        "each planner run for every seed. Writes one row per run to DIR/runs.csv (or .parquet), the "
        "cumulative VoI by hour to DIR/voi_curve.csv, simulate's JSON per cell to DIR/cells/, and the "
        "sweep's specification to DIR/manifest.json.",
        epilog="VALUES: comma-separated items, each a value, START:STOP:STEP (decimals, STOP included) or "
        "START..STOP (whole numbers); flags take true/false. A dataset may carry its own options: "
        "--dataset buffalo.csv@hours=700,align-starts. Example: uavmon sweep --dataset zebra "
        "--param epsilon=0:1:0.2 --param grid=2..8 --runs 10 --out sweeps/zebra --plots")
    add_scenario_arguments(p, many_datasets=True)
    g = p.add_argument_group("sweep")
    g.add_argument("--param", action="append", metavar="NAME=VALUES",
                   help=f"a swept option ({', '.join(SWEEPABLE)}); repeat for a cross product")
    g.add_argument("--planner", default="mdp", metavar="LIST",
                   help="comma-separated planners (mdp, greedy, tsp, random) or all (default: mdp)")
    g.add_argument("--runs", default="10", metavar="N",
                   help="seeds (run indices 0..N-1) per cell and planner (default: 10)")
    g.add_argument("--executor", default="local", metavar="local|dask://HOST:PORT",
                   help="local worker processes (default) or the Dask scheduler at HOST:PORT")
    g.add_argument("--workers", default=None, metavar="N",
                   help="local: worker processes (default: all cores); dask: wait for N workers")
    g.add_argument("--dask-timeout", default="10", metavar="S",
                   help="seconds to reach the Dask scheduler and its workers (default: 10)")
    g.add_argument("--out", required=True, metavar="DIR", help="output directory (new or empty, or with "
                   "--resume a sweep to continue)")
    g.add_argument("--resume", action="store_true",
                   help="continue the sweep in --out: skip the runs already there")
    g.add_argument("--format", default="csv", choices=("csv", "parquet"), help="table format (default: csv)")
    g.add_argument("--plots", action="store_true", help="also write the figures into DIR/plots")
    g.add_argument("--no-progress", action="store_true", help="no progress bar (failures are still reported)")
    defaults = {dest: p.get_default(dest) for dest in SWEEPABLE.values()}
    # Left None, so that an option both given and swept can be refused (see spec.build_spec).
    p.set_defaults(func=run, scenario_defaults=defaults,
                   **{SWEEPABLE[n]: None for n in SWEEPABLE if n not in FLAGS})


def run(args: argparse.Namespace) -> int:
    from uavmon.planners import parse_planner_list
    from uavmon.sweep.executors import make_executor
    from uavmon.sweep.runner import COMPLETE, INTERRUPTED, run_sweep
    from uavmon.sweep.spec import build_spec
    from uavmon.sweep.store import SweepStore

    planners = parse_planner_list(args.planner)
    runs = positive_int("--runs", args.runs, maximum=100_000)
    spec = build_spec(args, args.scenario_defaults, planners, runs)
    workers = None if args.workers is None else positive_int("--workers", args.workers, maximum=1024)
    executor = make_executor(args.executor, workers, positive_float("--dask-timeout", args.dask_timeout))
    if args.format == "parquet":
        _require_pyarrow()
    if args.executor.strip() == "local":
        _check_local_datasets(spec)
    out = Path(args.out)
    options = {k: v for k, v in vars(args).items() if k not in ("func", "scenario_defaults", "command")}
    store = SweepStore.open(out, spec, args.format, args.resume, executor.description, options)
    report = run_sweep(store, executor, bar=not args.no_progress)

    if report.state == INTERRUPTED:
        print(f"uavmon sweep: interrupted; {len(store.rows)} of {spec.n_runs} runs are kept in {out} "
              "(continue with --resume)", file=sys.stderr)
        return EXIT_INTERRUPTED
    print_summary(store)
    print(f"{len(store.rows)} of {spec.n_runs} runs done ({report.ran - report.failed} now, {report.resumed} "
          f"already in {out}) in {report.seconds:.1f} s on {store.executor}; table: "
          f"{out / ('runs.' + args.format)}")
    if args.plots:
        from uavmon.cli.plot import plot_sweep_dir

        written = plot_sweep_dir(out, out / "plots") if store.rows else []
        print(f"{len(written)} figures in {out / 'plots'}" if written else
              "no figures: no parameter takes more than one value on any dataset")
    if report.state != COMPLETE:
        raise OperationFailed(f"{report.failed} of {spec.n_runs} runs failed (listed in "
                              f"{out / 'failures.csv'}); --resume runs them again")
    return 0


def print_summary(store: Any) -> None:
    """One line per cell and planner: VoI, events, delay median (mean over its runs)."""
    import numpy as np
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    spec = store.spec
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for key, row in store.rows.items():
        groups.setdefault((key[0], key[1]), []).append(row)
    if not groups or len(groups) > SUMMARY_ROWS:
        return
    table = Table(title=f"sweep: {len(spec.cells)} cells x {len(spec.planners)} planners x {spec.runs} runs",
                  title_justify="left")
    swept = [a.name for a in spec.axes]
    for column in ("dataset", *swept, "planner", "runs", "VoI (mean ± std)", "collected / generated",
                   "delay median (min)"):
        table.add_column(escape(column), justify="left" if column in ("dataset", "planner") else "right")
    for cell in spec.cells:
        for planner in spec.planners:
            rows = groups.get((cell.cell, planner))
            if not rows:
                continue
            voi = np.array([r["voi_total"] for r in rows])
            std = voi.std(ddof=1) if len(voi) > 1 else 0.0
            medians = [r["delay_median_min"] for r in rows if r["delay_median_min"] is not None]
            collected = np.mean([r["events_collected"] for r in rows])
            table.add_row(*(escape(str(x)) for x in (
                Path(cell.dataset).name, *dict(cell.values).values(), planner, len(rows),
                f"{voi.mean():.1f} ± {std:.1f}", f"{collected:.1f} / {rows[0]['events_generated']}",
                f"{np.mean(medians):.0f}" if medians else "-")))
    Console(width=160).print(table)


def _require_pyarrow() -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise BadInput("--format parquet: needs pyarrow (pip install 'uavmon[parquet]')") from None


def _check_local_datasets(spec: Any) -> None:
    """A path that is neither a built-in dataset nor a file is refused before anything runs."""
    from uavmon.traces import builtin_name

    for entry in spec.datasets:
        if builtin_name(entry.dataset) is None and not Path(entry.dataset).is_file():
            raise BadInput(f"--dataset {entry.text}: no such file, and not zebra or tortoise")
