"""One run of a sweep, as a task any executor can ship: small to send, cached where it runs.

A task names its scenario by options only; the worker process loads the tracks once per
`TracksSource` and builds each scenario once (small LRU caches, guarded by a lock for
threaded Dask workers), so no arrays travel with a task. The run itself is
`uavmon.sim.batch.run_once`, exactly what `uavmon simulate` does for the same options and
seed. Any exception becomes a failed `RunOutcome` naming the error, so one bad run never
takes the others' results with it.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from uavmon.errors import UavmonError
from uavmon.model.tracks import Tracks
from uavmon.sim.metrics import RunMetrics
from uavmon.sim.scenario import Scenario
from uavmon.sim.scenario_options import (
    ScenarioOptions,
    TracksSource,
    scenario_from_tracks,
    scenario_parameters,
)

TRACKS_CACHED = 2  # datasets can be large (13 M fixes for 1,000 zebras); scenarios are small beside them
SCENARIOS_CACHED = 16


@dataclass(frozen=True)
class RunTask:
    """Run `run` of `planner` on the scenario `options` (cell `cell` of the sweep)."""

    cell: str
    options: ScenarioOptions  # its dataset is the path the worker opens (absolute for local files)
    planner: str
    run: int

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.cell, self.planner, self.run)


@dataclass
class RunOutcome:
    """What came back: the metrics and the scenario's parameters, or the error."""

    task: RunTask
    metrics: RunMetrics | None = None
    parameters: dict[str, Any] | None = None
    error: str | None = None
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


class _Lru:
    """A small least-recently-used map that builds missing entries under one lock."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.items: OrderedDict[Any, Any] = OrderedDict()

    def get(self, key: Any, build: Any) -> Any:
        if key in self.items:
            self.items.move_to_end(key)
            return self.items[key]
        value = build()
        self.items[key] = value
        while len(self.items) > self.size:
            self.items.popitem(last=False)
        return value


_LOCK = threading.Lock()
_TRACKS = _Lru(TRACKS_CACHED)
_SCENARIOS = _Lru(SCENARIOS_CACHED)


def cached_scenario(options: ScenarioOptions) -> tuple[Scenario, dict[str, Any]]:
    """The scenario of `options` and its parameters (as simulate's JSON records them)."""
    def build() -> tuple[Scenario, dict[str, Any]]:
        source: TracksSource = options.tracks_source()
        tracks: Tracks = _TRACKS.get(source, source.load)
        scenario = scenario_from_tracks(options, tracks)
        return scenario, scenario_parameters(options, scenario)

    with _LOCK:
        return _SCENARIOS.get(options, build)


def run_task(task: RunTask) -> RunOutcome:
    """Run one task; never raises for a failing run."""
    from uavmon.sim.batch import run_once

    start = time.perf_counter()
    try:
        scenario, parameters = cached_scenario(task.options)
        metrics = run_once(scenario, task.planner, task.options.seed, task.run, task.options.vehicle)
    except Exception as exc:
        return RunOutcome(task, error=describe_error(exc), seconds=time.perf_counter() - start)
    return RunOutcome(task, metrics, parameters, seconds=time.perf_counter() - start)


def describe_error(exc: BaseException) -> str:
    """One line: a user error's own message, otherwise the exception's type and message."""
    text = str(exc) if isinstance(exc, UavmonError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split()) or type(exc).__name__


def serve(conn: Any) -> None:
    """A local worker process: run each task that arrives on `conn` and send back its outcome,
    until None or the end of the pipe. Ctrl-C reaches the whole process group, but only the
    parent acts on it (it stops the workers itself and keeps what has finished)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        conn.send(run_task(task))
