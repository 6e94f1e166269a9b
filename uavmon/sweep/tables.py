"""The sweep's tidy tables: one row per run, and the cumulative VoI of each run by the hour.

`runs.csv` (or `.parquet`): key columns `cell`, `planner`, `run`; every scenario parameter a
column (`dataset` as given, `grid` as RxC with `rows`/`cols`, `epsilon`, `gamma`, `hours`
(the span simulated), `area_w_km`, `area_h_km`, `seed`, `dt_stay_min`, `align_starts`,
`true_scale`, `keep_aspect`); every metric a column: `voi_total`, `events_generated`,
`events_collected`, `collected_fraction`, the run's own delay quartiles `delay_q1_min`,
`delay_median_min`, `delay_q3_min`, `delay_mean_min`, `delay_max_min` (empty when it collected
nothing), `encounters` (animal-rounds within r), `encounter_episodes`, `visits`.

`voi_curve.csv`: `cell`, `planner`, `run`, `hour`, `voi_cumulative` — the VoI collected by
the end of hour `hour` (1-based; simulate's `voi_curve[hour - 1]`), joined to runs on the key.

CSV: UTF-8, comma, a header, floats written so they read back exactly, `true`/`false`.
Each table is written whole and atomically, so a reader never sees a partial file.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from uavmon.atomic import atomic_open
from uavmon.errors import BadInput
from uavmon.sim.summary import delay_summary
from uavmon.sweep.journal import RunRecord

Schema = tuple[tuple[str, str], ...]  # (column, kind: str | int | float | bool)
KEY_COLUMNS: Schema = (("cell", "str"), ("planner", "str"), ("run", "int"))
PARAM_COLUMNS = (
    ("dataset", "str"), ("grid", "str"), ("rows", "int"), ("cols", "int"), ("epsilon", "float"),
    ("gamma", "float"), ("hours", "float"), ("area_w_km", "float"), ("area_h_km", "float"), ("seed", "int"),
    ("dt_stay_min", "float"), ("align_starts", "bool"), ("true_scale", "bool"), ("keep_aspect", "bool"),
)
METRIC_COLUMNS = (
    ("voi_total", "float"), ("events_generated", "int"), ("events_collected", "int"),
    ("collected_fraction", "float"), ("delay_q1_min", "float"), ("delay_median_min", "float"),
    ("delay_q3_min", "float"), ("delay_mean_min", "float"), ("delay_max_min", "float"), ("encounters", "int"),
    ("encounter_episodes", "int"), ("visits", "int"),
)
RUN_COLUMNS = KEY_COLUMNS + PARAM_COLUMNS + METRIC_COLUMNS
CURVE_COLUMNS = (*KEY_COLUMNS, ("hour", "int"), ("voi_cumulative", "float"))
FORMATS = ("csv", "parquet")


def run_row(record: RunRecord) -> dict[str, Any]:
    """The runs-table row of one record (its parameters carry the dataset as the user gave it)."""
    p, m = record.parameters, record.metrics
    delays = delay_summary(m.delays_min)
    return {
        "cell": record.cell, "planner": record.planner, "run": record.run,
        "dataset": p["dataset"], "grid": p["grid"], "rows": p["rows"], "cols": p["cols"],
        "epsilon": p["epsilon"], "gamma": p["gamma"], "hours": p["hours"], "area_w_km": p["area_km"][0],
        "area_h_km": p["area_km"][1], "seed": p["seed"], "dt_stay_min": p["dt_stay_min"],
        "align_starts": p["align_starts"], "true_scale": p["true_scale"], "keep_aspect": p["keep_aspect"],
        "voi_total": m.voi_total, "events_generated": m.events_generated,
        "events_collected": m.events_collected,
        "collected_fraction": m.events_collected / m.events_generated if m.events_generated else 0.0,
        "delay_q1_min": delays["q1"], "delay_median_min": delays["median"], "delay_q3_min": delays["q3"],
        "delay_mean_min": delays["mean"], "delay_max_min": delays["max"], "encounters": m.encounters,
        "encounter_episodes": m.encounter_episodes, "visits": m.visits,
    }


def curve_columns(records: Iterable[RunRecord]) -> dict[str, list[Any]]:
    """The voi_curve table as columns, runs in the given order, hours ascending."""
    records = list(records)
    lengths = [len(r.metrics.voi_curve) for r in records]
    return {
        "cell": [r.cell for r, n in zip(records, lengths, strict=True) for _ in range(n)],
        "planner": [r.planner for r, n in zip(records, lengths, strict=True) for _ in range(n)],
        "run": np.repeat([r.run for r in records], lengths).astype(np.int64).tolist(),
        "hour": [h for n in lengths for h in range(1, n + 1)],
        "voi_cumulative": np.concatenate([r.metrics.voi_curve for r in records]).tolist() if records else [],
    }


def write_table(path: Path, schema: Schema, columns: dict[str, list[Any]], fmt: str) -> None:
    """Replace `path` with the table, atomically."""
    table = TableBuffer(schema, fmt)
    table.add(None, columns)
    table.write(path, [None])


class TableBuffer:
    """A table built a key at a time and written whole, atomically, in a given key order.

    For CSV each key's rows are formatted once, when added, so rewriting a growing table
    while a sweep runs is a join of text, not a new formatting of every row."""

    def __init__(self, schema: Schema, fmt: str) -> None:
        self.schema, self.fmt = schema, fmt
        self._parts: dict[Any, Any] = {}

    def add(self, key: Any, columns: dict[str, list[Any]]) -> None:
        self._parts[key] = _csv_text(self.schema, columns) if self.fmt == "csv" else columns

    def write(self, path: Path, keys: Iterable[Any]) -> None:
        present = [k for k in keys if k in self._parts]
        if self.fmt == "parquet":
            names = [name for name, _ in self.schema]
            columns = {n: [v for k in present for v in self._parts[k][n]] for n in names}
            _write_parquet(path, self.schema, columns)
            return
        with atomic_open(path, "w", newline="") as handle:
            handle.write(",".join(name for name, _ in self.schema) + "\n")
            handle.writelines(self._parts[k] for k in present)


def _csv_text(schema: Schema, columns: dict[str, list[Any]]) -> str:
    """The CSV lines of these rows (no header), formatted a column at a time (fast for the
    hundreds of thousands of rows a curve table has)."""
    formatted = [_csv_column(columns[name], kind) for name, kind in schema]
    return "".join(line + "\n" for line in map(",".join, zip(*formatted, strict=True)))


def rows_to_columns(rows: list[dict[str, Any]], schema: Schema) -> dict[str, list[Any]]:
    return {name: [row[name] for row in rows] for name, _ in schema}


def read_table(path: Path, schema: Schema) -> dict[str, list[Any]]:
    """A table written by `write_table` (by extension: .csv or .parquet), typed by `schema`;
    BadInput naming the file, line and column when it is not one."""
    if path.suffix == ".parquet":
        return _read_parquet(path, schema)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInput(f"{path}: cannot read the table ({exc})") from None
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    missing = [name for name, _ in schema if header is None or name not in header]
    if missing:
        raise BadInput(f"{path}:1: not a sweep table (no column {missing[0]!r})")
    index = {name: header.index(name) for name, _ in schema}
    columns: dict[str, list[Any]] = {name: [] for name, _ in schema}
    for line, row in enumerate(reader, start=2):
        if not row:
            continue
        for name, kind in schema:
            i = index[name]
            cell = row[i] if i < len(row) else None
            try:
                columns[name].append(_parse(cell, kind))
            except ValueError:
                raise BadInput(f"{path}:{line}: column {name!r}: expected {kind}, got {cell!r}") from None
    return columns


def _csv_column(values: list[Any], kind: str) -> list[str]:
    if kind == "float":  # repr: the shortest text that reads back as the same float
        return ["" if v is None else repr(float(v)) for v in values]
    if kind == "bool":
        return ["true" if v else "false" for v in values]
    if kind == "int":
        return [str(int(v)) for v in values]
    quoted = {v: _csv_quote("" if v is None else str(v)) for v in set(values)}
    return [quoted[v] for v in values]


def _csv_quote(text: str) -> str:
    """RFC 4180: a field with a comma, quote or line break is quoted, its quotes doubled."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _parse(text: str | None, kind: str) -> Any:
    if text is None:
        raise ValueError("missing")
    if kind == "str":
        return text
    if text == "":
        if kind == "float":
            return None
        raise ValueError("empty")
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    raise ValueError(text)


def _arrow_schema(schema: Schema) -> Any:
    import pyarrow as pa

    types = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_()}
    return pa.schema([(name, types[kind]) for name, kind in schema])


def _write_parquet(path: Path, schema: Schema, columns: dict[str, list[Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pydict({name: columns[name] for name, _ in schema}, schema=_arrow_schema(schema))
    with atomic_open(path, "wb", encoding=None) as handle:
        pq.write_table(table, handle)


def _read_parquet(path: Path, schema: Schema) -> dict[str, list[Any]]:
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise BadInput(f"{path}: reading Parquet needs pyarrow (pip install 'uavmon[parquet]')") from None
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise BadInput(f"{path}: not a Parquet table ({' '.join(str(exc).split())})") from None
    missing = [name for name, _ in schema if name not in table.column_names]
    if missing:
        raise BadInput(f"{path}: not a sweep table (no column {missing[0]!r})")
    return {name: table.column(name).to_pylist() for name, _ in schema}
