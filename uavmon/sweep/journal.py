"""The sweep's record of finished runs: `journal.jsonl`, one JSON line per run, append-only.

Each line is written whole with one `write` and flushed, so a killed sweep loses at most the
line it was writing; `read_journal` drops a torn last line (and `Journal` cuts it off before
appending). Per line: the run's key (cell, planner, run), the scenario's parameters (as
simulate's JSON records them) and every metric of `RunMetrics`, arrays as base64 of
little-endian float64 so they come back bit for bit. The tables and the per-cell JSON are
made from these records; `--resume` reads them to know what is done.
"""

from __future__ import annotations

import base64
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from uavmon.atomic import write_bytes
from uavmon.errors import OperationFailed
from uavmon.sim.metrics import EnduranceStats, RunMetrics

FORMAT = 1


@dataclass
class RunRecord:
    cell: str
    planner: str
    run: int
    parameters: dict[str, Any]
    metrics: RunMetrics

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.cell, self.planner, self.run)


_COUNTS = ("events_generated", "events_collected", "encounters", "encounter_episodes", "visits")
_ARRAYS = ("voi_curve", "delays_min")


def encode(record: RunRecord) -> str:
    m = record.metrics
    metrics: dict[str, Any] = {"voi_total": m.voi_total}
    metrics.update({name: getattr(m, name) for name in _COUNTS})
    metrics.update({name: _pack(getattr(m, name)) for name in _ARRAYS})
    if m.endurance is not None:
        metrics["endurance"] = endurance_fields(m.endurance)
    data = {"v": FORMAT, "cell": record.cell, "planner": record.planner, "run": record.run,
            "parameters": record.parameters, "metrics": metrics}
    return json.dumps(data, separators=(",", ":"), allow_nan=False) + "\n"


def endurance_fields(stats: EnduranceStats) -> dict[str, float]:
    """The endurance figures of a run as JSON (the lowest charge of an unlimited battery is null)."""
    lowest = stats.lowest_wh if stats.lowest_wh != float("inf") else None
    return {"flights": stats.flights, "ground_s": stats.ground_s, "energy_wh": stats.energy_wh,
            "lowest_wh": lowest}


def decode(line: str) -> RunRecord:
    """A record from one line; ValueError/KeyError/TypeError when it is not one."""
    data = json.loads(line)
    if data.get("v") != FORMAT:
        raise ValueError(f"journal format {data.get('v')!r}, expected {FORMAT}")
    m = data["metrics"]
    metrics = RunMetrics(voi_total=float(m["voi_total"]), **{name: _unpack(m[name]) for name in _ARRAYS},
                         **{name: int(m[name]) for name in _COUNTS})
    if "endurance" in m:
        e = m["endurance"]
        metrics.endurance = EnduranceStats(int(e["flights"]), float(e["ground_s"]), float(e["energy_wh"]),
                                           float("inf") if e["lowest_wh"] is None else float(e["lowest_wh"]))
    return RunRecord(str(data["cell"]), str(data["planner"]), int(data["run"]), dict(data["parameters"]),
                     metrics)


def read_journal(path: Path) -> tuple[list[RunRecord], int]:
    """The records of a journal, and the byte length of its valid part.

    Every record ends with a newline, so text after the last one is a line torn by a killed
    sweep and is left out. A complete line that is not a record means the file was damaged
    otherwise: an OperationFailed naming the line.
    """
    if not path.exists():
        return [], 0
    *complete, _torn = path.read_bytes().split(b"\n")
    records: list[RunRecord] = []
    valid = 0
    for number, line in enumerate(complete, start=1):
        if line.strip():
            try:
                records.append(decode(line.decode("utf-8")))
            except (ValueError, KeyError, TypeError) as exc:
                raise OperationFailed(f"{path}:{number}: not a run record ({exc}); the sweep's journal "
                                      "is damaged") from None
        valid += len(line) + 1
    return records, valid


class Journal:
    """Appends records to `journal.jsonl`; `sync` makes them durable (fsync)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        _, valid = read_journal(path)
        if path.exists() and path.stat().st_size != valid:
            write_bytes(path, path.read_bytes()[:valid])  # drop a torn last line before appending
        self._handle: IO[str] = open(path, "a", encoding="utf-8", newline="\n")  # noqa: SIM115

    def append(self, record: RunRecord) -> None:
        self._handle.write(encode(record))
        self._handle.flush()

    def sync(self) -> None:
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def close(self) -> None:
        if not self._handle.closed:
            self.sync()
            self._handle.close()


def _pack(values: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f8").tobytes()).decode("ascii")


def _unpack(text: str) -> np.ndarray:
    data = base64.b64decode(text.encode("ascii"), validate=True)
    return np.frombuffer(data, dtype="<f8").astype(np.float64)
