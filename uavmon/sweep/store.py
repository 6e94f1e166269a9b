"""A sweep's output directory, kept valid at every instant.

    DIR/manifest.json      the specification, versions, executor, progress and failures
    DIR/journal.jsonl      every finished run, appended as it completes (see `journal`)
    DIR/runs.csv           one row per run (or runs.parquet; see `tables`)
    DIR/voi_curve.csv      cumulative VoI per run and hour (or voi_curve.parquet)
    DIR/failures.csv       the runs that failed in the last session, with their parameters
    DIR/cells/<cell>.json  per finished cell: exactly what `uavmon simulate --json` writes for
                           its options, planners, runs and seed

Tables, manifest and cell files are rewritten whole and atomically: at most every few
seconds while the sweep runs (never more than a tenth of the time), and at its end, Ctrl-C
included. Rows are in the specification's order, whatever order the runs finished in, so
the same sweep gives the same bytes on any executor.
"""

from __future__ import annotations

import contextlib
import functools
import json
import platform
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from uavmon import __version__
from uavmon.atomic import write_text
from uavmon.errors import BadInput
from uavmon.planners import planner_is_deterministic
from uavmon.sim.metrics import RunMetrics
from uavmon.sim.summary import summarise
from uavmon.sweep.journal import Journal, RunRecord, read_journal
from uavmon.sweep.spec import Cell, SweepSpec
from uavmon.sweep.tables import (
    CURVE_COLUMNS,
    RUN_COLUMNS,
    TableBuffer,
    curve_columns,
    rows_to_columns,
    run_row,
    write_table,
)
from uavmon.sweep.worker import RunOutcome, RunTask

MANIFEST = "manifest.json"
JOURNAL = "journal.jsonl"
FLUSH_EVERY_S = 2.0
FLUSH_SHARE = 0.1  # table writing may take at most this share of the wall time
FAILURE_COLUMNS = (("cell", "str"), ("planner", "str"), ("run", "int"), ("parameters", "str"),
                   ("error", "str"))
VERSIONED = ("numpy", "pyproj", "matplotlib", "dask", "distributed", "pyarrow", "rich")


def table_name(stem: str, fmt: str) -> str:
    return f"{stem}.{fmt}"


@dataclass
class Failure:
    task: RunTask
    parameters: str
    error: str

    def line(self) -> str:
        return f"{self.parameters} planner={self.task.planner} run={self.task.run}: {self.error}"


@dataclass
class SweepStore:
    """Everything a sweep has produced so far, and the files that show it."""

    out: Path
    spec: SweepSpec
    fmt: str
    executor: str = ""
    options: dict[str, Any] = field(default_factory=dict)  # the sweep's options as parsed
    state: str = "running"
    rows: dict[tuple[str, str, int], dict[str, Any]] = field(default_factory=dict)
    failures: list[Failure] = field(default_factory=list)
    resumed: int = 0
    recorded: int = 0  # runs the last `record` filed (a deterministic planner's one outcome: all)
    _open_cells: dict[str, dict[tuple[str, int], RunRecord]] = field(default_factory=dict)
    _journal: Journal | None = None
    _last_flush: float = 0.0
    _flush_cost: float = 0.0
    _started: str = ""
    _deterministic: dict[str, bool] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._cells = {c.cell: c for c in self.spec.cells}
        spec = self.spec
        self._tasks = [RunTask(c.cell, _worker_options(c), planner, k)
                       for c in spec.cells for planner in spec.planners for k in range(spec.runs)]
        self._runs_table = TableBuffer(RUN_COLUMNS, self.fmt)
        self._curve_table = TableBuffer(CURVE_COLUMNS, self.fmt)

    # -- opening -------------------------------------------------------------------------
    @classmethod
    def open(cls, out: Path, spec: SweepSpec, fmt: str, resume: bool, executor: str,
             options: dict[str, Any]) -> SweepStore:
        """Check `out` (new or empty, or a sweep to resume in the same format) and load what is done."""
        manifest = out / MANIFEST
        if out.exists() and not out.is_dir():
            raise BadInput(f"--out: {str(out)!r} exists and is not a directory")
        previous: dict[str, Any] = {}
        if resume:
            if not manifest.is_file():
                raise BadInput(f"--resume: {str(out)!r} holds no sweep ({MANIFEST} is missing)")
            previous = _read_manifest(manifest)
            if previous.get("format") != fmt:
                raise BadInput(f"--format {fmt}: {str(out)!r} holds a {previous.get('format')} sweep; "
                               f"resume it with --format {previous.get('format')}")
        elif out.is_dir() and any(out.iterdir()):
            what = "a sweep" if manifest.exists() else "other files"
            raise BadInput(f"--out: {str(out)!r} already holds {what}; pass --resume to continue a sweep "
                           "or choose an empty directory")
        store = cls(out, spec, fmt, executor, options)
        store._started = previous.get("started", _now())
        records, _ = read_journal(out / JOURNAL)
        wanted = {t.key for t in store.tasks()}
        for record in records:
            if record.key in wanted and record.key not in store.rows:
                store._add(record)
                store.resumed += 1
        return store

    def begin(self, executor: str) -> None:
        """Start writing: the directory, the journal (its torn tail cut off), the first files."""
        self.executor = executor
        (self.out / "cells").mkdir(parents=True, exist_ok=True)
        self._journal = Journal(self.out / JOURNAL)
        self.flush()

    def tasks(self) -> list[RunTask]:
        """Every run of the sweep, in the specification's order (cells, planners, runs)."""
        return self._tasks

    def todo(self) -> list[RunTask]:
        """The runs still to do. A deterministic planner's runs are all one flight (only the
        Generator differs between runs of a cell): its run 0 is flown, and `record` files
        it under every run still missing."""
        missing = [t for t in self.tasks() if t.key not in self.rows]
        once = {(t.cell, t.planner) for t in missing if self._flown_once(t.planner)}
        out = [t for t in missing if not self._flown_once(t.planner)]
        out += [t for t in self.tasks() if t.run == 0 and (t.cell, t.planner) in once]
        order = {t.key: i for i, t in enumerate(self.tasks())}
        return sorted(out, key=lambda t: order[t.key])

    def _flown_once(self, planner: str) -> bool:
        cache = self._deterministic
        if planner not in cache:
            cache[planner] = planner_is_deterministic(planner)
        return cache[planner]

    # -- recording -----------------------------------------------------------------------
    def record(self, outcome: RunOutcome) -> Failure | None:
        """Keep a finished run (journal first), or note its failure; returns the failure. A
        deterministic planner's run 0 is kept as every one of its runs not yet recorded
        (`recorded` tells how many runs the outcome stood for)."""
        task = outcome.task
        cell = self._cells[task.cell]
        self.recorded = 1
        if not outcome.ok or outcome.metrics is None or outcome.parameters is None:
            failure = Failure(task, cell.describe(), outcome.error or "no result")
            self.failures.append(failure)
            return failure
        parameters = outcome.parameters | {"dataset": cell.dataset}  # as the user gave it, in place
        runs = [task.run]
        if task.run == 0 and self._flown_once(task.planner):
            runs = [k for k in range(self.spec.runs) if (task.cell, task.planner, k) not in self.rows]
        assert self._journal is not None
        for k in runs:
            record = RunRecord(task.cell, task.planner, k, parameters, outcome.metrics)
            self._journal.append(record)
            self._add(record)
        self.recorded = max(len(runs), 1)
        return None

    def _add(self, record: RunRecord) -> None:
        row = run_row(record)
        self.rows[record.key] = row
        self._runs_table.add(record.key, rows_to_columns([row], RUN_COLUMNS))
        self._curve_table.add(record.key, curve_columns([record]))
        self._open_cells.setdefault(record.cell, {})[(record.planner, record.run)] = record

    # -- writing -------------------------------------------------------------------------
    def flush_due(self) -> bool:
        now = time.perf_counter()
        return now - self._last_flush >= max(FLUSH_EVERY_S, self._flush_cost / FLUSH_SHARE)

    def flush(self) -> None:
        """Write every file from what is recorded now (each one atomically)."""
        start = time.perf_counter()
        if self._journal is not None:
            self._journal.sync()
        self._write_finished_cells()
        keys = [t.key for t in self.tasks()]
        self._runs_table.write(self.out / table_name("runs", self.fmt), keys)
        self._curve_table.write(self.out / table_name("voi_curve", self.fmt), keys)
        self._write_failures()
        write_text(self.out / MANIFEST, json.dumps(self.manifest(), indent=1, allow_nan=False) + "\n")
        self._last_flush = time.perf_counter()
        self._flush_cost = self._last_flush - start

    def close(self, state: str) -> None:
        """Write the final files (if writing had begun) with the sweep's final state."""
        self.state = state
        if self._journal is None:
            return
        try:
            self.flush()
        finally:
            self._journal.close()

    def _write_finished_cells(self) -> None:
        """Each cell whose runs are all done: its simulate-identical JSON, then its delays are dropped."""
        needed = len(self.spec.planners) * self.spec.runs
        for cell_key in [k for k, runs in self._open_cells.items() if len(runs) == needed]:
            runs = self._open_cells.pop(cell_key)
            results = []
            for planner in self.spec.planners:
                metrics: list[RunMetrics] = [runs[(planner, k)].metrics for k in range(self.spec.runs)]
                parameters = runs[(planner, 0)].parameters | {"runs": self.spec.runs,
                                                               "planners": list(self.spec.planners)}
                results.append(summarise(planner, metrics, parameters))
            text = json.dumps(results, indent=1, allow_nan=False) + "\n"  # as simulate --json writes it
            write_text(self.out / "cells" / f"{cell_key}.json", text)
            for record in runs.values():
                record.metrics.delays_min = np.zeros(0)  # the row already holds this run's quartiles

    def _write_failures(self) -> None:
        path = self.out / table_name("failures", "csv")
        if not self.failures:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
            return
        write_table(path, FAILURE_COLUMNS, rows_to_columns(self._failure_rows(), FAILURE_COLUMNS), "csv")

    def _failure_rows(self, limit: int | None = None) -> list[dict[str, Any]]:
        return [{"cell": f.task.cell, "planner": f.task.planner, "run": f.task.run,
                 "parameters": f.parameters, "error": f.error} for f in self.failures[:limit]]

    def manifest(self) -> dict[str, Any]:
        done = sum(1 for t in self.tasks() if t.key in self.rows)
        return {
            "uavmon_sweep": 1,
            "state": self.state,
            "started": self._started,
            "updated": _now(),
            "options": self.options,
            "executor": self.executor,
            "format": self.fmt,
            "tables": {"runs": table_name("runs", self.fmt), "voi_curve": table_name("voi_curve", self.fmt),
                       "journal": JOURNAL, "cells": "cells/<cell>.json", "failures": "failures.csv"},
            "runs_total": self.spec.n_runs,
            "runs_done": done,
            "runs_failed": len(self.failures),
            "failures": self._failure_rows(limit=100),
            "versions": versions(),
            "spec": self.spec.to_json(),
        }


@functools.cache
def versions() -> dict[str, str | None]:
    found: dict[str, str | None] = {"uavmon": __version__, "python": sys.version.split()[0],
                                    "platform": platform.platform()}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def _worker_options(cell: Cell) -> Any:
    """The cell's options with a local file's path made absolute, for workers elsewhere."""
    from dataclasses import replace

    path = Path(cell.options.dataset)
    return replace(cell.options, dataset=str(path.resolve())) if path.is_file() else cell.options


def _read_manifest(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise BadInput(f"--resume: {path} is not a sweep manifest ({exc})") from None
    if not isinstance(data, dict) or data.get("uavmon_sweep") != 1:
        raise BadInput(f"--resume: {path} is not a sweep manifest")
    return data


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
