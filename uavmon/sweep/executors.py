"""Where a sweep's runs execute, behind one small interface.

    with make_executor("local", workers=2) as executor:       # or "dask://HOST:PORT"
        for outcome in executor.run(tasks):                    # in completion order
            ...

`run` keeps a bounded number of tasks in flight (so a million-run sweep is not a million
futures) and yields a `RunOutcome` for every task: a run that raised, or whose worker died,
comes back as a failed outcome, never as an exception. Leaving the `with` block early
(Ctrl-C, an error in the caller) cancels what has not started and stops the workers.

- `LocalExecutor`: worker processes (spawned: the parent has threads, such as the progress
  bar's, that fork would copy half-way). Workers ignore SIGINT; the parent handles it.
- `DaskExecutor`: a `distributed.Client` at a scheduler; uavmon must be importable on its
  workers, and a dataset path must name the same file there.
"""

from __future__ import annotations

import contextlib
import os
import re
import uuid
from collections import deque
from collections.abc import Iterable, Iterator
from typing import Any, Protocol

from uavmon.errors import BadInput, OperationFailed
from uavmon.sweep.worker import RunOutcome, RunTask, run_task, serve

IN_FLIGHT_PER_WORKER = 8  # Dask: tasks submitted per worker ahead of their results
TASKS_PER_LOCAL_WORKER = 2  # local: one running, one waiting in its pipe
MAX_DEATHS_AT_START = 3  # replacement workers that die before any result: give up, do not loop
_DASK_ADDRESS = re.compile(r"^dask://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>\d{1,5})/?$")


class Executor(Protocol):
    """Runs tasks somewhere; see the module docstring."""

    description: str
    workers: int

    def __enter__(self) -> Executor: ...
    def __exit__(self, *exc: object) -> None: ...
    def run(self, tasks: Iterable[RunTask]) -> Iterator[RunOutcome]: ...


def available_cores() -> int:
    """Cores this process may use (its CPU affinity), at least 1."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def make_executor(text: str, workers: int | None, timeout_s: float = 10.0) -> Executor:
    """`local` or `dask://HOST:PORT` (checked here: a bad spelling is BadInput, exit 2)."""
    spec = text.strip()
    if spec == "local":
        return LocalExecutor(workers or available_cores())
    if spec.startswith("dask://"):
        match = _DASK_ADDRESS.match(spec)
        if match is None or not 1 <= int(match.group("port")) <= 65535:
            raise BadInput(f"--executor: expected dask://HOST:PORT (port 1-65535), got {text!r}")
        return DaskExecutor(f"tcp://{match.group('host')}:{int(match.group('port'))}", workers, timeout_s)
    raise BadInput(f"--executor: expected local or dask://HOST:PORT, got {text!r}")


class _Worker:
    """One worker process and the pipe to it; `tasks` are those sent and not yet answered."""

    def __init__(self, context: Any) -> None:
        self.conn, child = context.Pipe(duplex=True)
        self.process = context.Process(target=serve, args=(child,), daemon=True, name="uavmon-sweep-worker")
        self.process.start()
        child.close()  # only the worker holds its end: if it dies, a read here ends (EOF) instead of hanging
        self.tasks: deque[RunTask] = deque()
        self.served = 0
        self.cell: str | None = None  # the cell of its last task: its caches hold that scenario

    def stop(self, kill: bool) -> None:
        if not kill and self.process.is_alive():
            with contextlib.suppress(OSError):
                self.conn.send(None)
            self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.terminate()
        self.process.join(timeout=5)
        self.conn.close()


class LocalExecutor:
    """Worker processes on this machine, each fed through its own pipe.

    A small pool of our own rather than `concurrent.futures`: its manager thread can hang at
    exit when a worker is stopped half-way through sending a result, and Ctrl-C must stop
    busy workers at once. A worker that dies fails only the runs it held; a new one replaces it.
    """

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.description = f"local, {workers} worker process{'es' if workers != 1 else ''}"
        self._pool: list[_Worker] = []
        self._context: Any = None

    def __enter__(self) -> LocalExecutor:
        import multiprocessing

        self._context = multiprocessing.get_context("spawn")
        self._pool = [_Worker(self._context) for _ in range(self.workers)]
        return self

    def __exit__(self, exc_type: object, *_: object) -> None:
        pool, self._pool = self._pool, []
        for worker in pool:
            worker.stop(kill=exc_type is not None)

    def run(self, tasks: Iterable[RunTask]) -> Iterator[RunOutcome]:
        from multiprocessing.connection import wait

        queue = _CellQueue(tasks)
        dead_at_start = 0

        def feed(worker: _Worker) -> None:
            while len(worker.tasks) < TASKS_PER_LOCAL_WORKER:
                task = queue.take(worker.cell, {w.cell for w in self._pool if w is not worker})
                if task is None:
                    return
                try:
                    worker.conn.send(task)
                except OSError:  # it died since we last looked; its sentinel will say so
                    queue.put_back(task)
                    return
                worker.tasks.append(task)
                worker.cell = task.cell

        for worker in self._pool:
            feed(worker)
        while any(w.tasks for w in self._pool) or queue:
            wait([handle for w in self._pool for handle in (w.conn, w.process.sentinel)])
            for index, worker in enumerate(self._pool):
                outcome = _receive(worker)
                if outcome is _NOT_YET:
                    continue
                if outcome is not None:
                    worker.tasks.popleft()
                    worker.served += 1
                    dead_at_start = 0
                    yield outcome
                else:
                    code = worker.process.exitcode
                    yield from (RunOutcome(t, error=f"its worker process died (exit code {code})")
                                for t in worker.tasks)
                    worker.stop(kill=True)
                    dead_at_start = dead_at_start + 1 if worker.served == 0 else 0
                    if dead_at_start >= MAX_DEATHS_AT_START:
                        raise OperationFailed(f"local worker processes exit as they start (exit code "
                                              f"{code}), {dead_at_start} times in a row; see the messages "
                                              "above")
                    self._pool[index] = worker = _Worker(self._context)
                feed(worker)


_NOT_YET = object()


class _CellQueue:
    """Tasks grouped by cell and handed out so that a worker keeps to one cell while it lasts,
    then takes a cell no other worker is on: each scenario is built (and its lazy caches
    filled) by about one worker instead of by all of them. Results do not depend on it."""

    def __init__(self, tasks: Iterable[RunTask]) -> None:
        self.groups: dict[str, deque[RunTask]] = {}
        for task in tasks:
            self.groups.setdefault(task.cell, deque()).append(task)

    def __bool__(self) -> bool:
        return bool(self.groups)

    def take(self, cell: str | None, others: set[str | None]) -> RunTask | None:
        if not self.groups:
            return None
        if cell not in self.groups:
            cell = next((c for c in self.groups if c not in others), None)
            if cell is None:  # every cell left has a worker on it: help the longest
                cell = max(self.groups, key=lambda c: len(self.groups[c]))
        group = self.groups[cell]
        task = group.popleft()
        if not group:
            del self.groups[cell]
        return task

    def put_back(self, task: RunTask) -> None:
        self.groups.setdefault(task.cell, deque()).appendleft(task)


def _receive(worker: _Worker) -> Any:
    """The worker's next outcome; _NOT_YET while it works (or idles); None when it has died."""
    try:
        if worker.tasks and worker.conn.poll():
            return worker.conn.recv()
    except (EOFError, OSError):
        return None
    return _NOT_YET if worker.process.is_alive() else None


class DaskExecutor:
    """A Dask cluster, through `distributed.Client`."""

    def __init__(self, address: str, workers: int | None, timeout_s: float) -> None:
        self.address = address
        self.wanted = workers
        self.timeout_s = timeout_s
        self.workers = workers or 0
        self.description = f"dask at {address}"
        self._client: Any = None
        self._futures: dict[str, Any] = {}

    def __enter__(self) -> DaskExecutor:
        from distributed import Client

        try:
            self._client = Client(self.address, timeout=self.timeout_s, set_as_default=False)
            if self.wanted:
                self._client.wait_for_workers(self.wanted, timeout=self.timeout_s)
        except (OSError, TimeoutError) as exc:
            if self._client is not None:
                self._client.close()
            raise OperationFailed(f"--executor dask: cannot use the scheduler at {self.address} "
                                  f"within {self.timeout_s:g} s: {' '.join(str(exc).split())}") from None
        self.workers = len(self._client.scheduler_info().get("workers", {})) or self.workers
        self.description = f"dask at {self.address}, {self.workers} worker{'s' if self.workers != 1 else ''}"
        return self

    def __exit__(self, *_: object) -> None:
        client, self._client = self._client, None
        if client is None:
            return
        if self._futures:
            client.cancel(list(self._futures.values()))
        self._futures.clear()
        client.close()

    def run(self, tasks: Iterable[RunTask]) -> Iterator[RunOutcome]:
        from distributed import as_completed

        session = uuid.uuid4().hex[:8]
        pending: dict[str, RunTask] = {}
        completed = as_completed(loop=self._client.loop)
        queue = iter(tasks)
        limit = max(1, self.workers) * IN_FLIGHT_PER_WORKER

        def fill() -> None:
            for task in queue:
                key = f"uavmon-run-{session}-{task.cell}-{task.planner}-{task.run}"
                future = self._client.submit(run_task, task, key=key, pure=False, retries=0)
                self._futures[key], pending[key] = future, task
                completed.add(future)
                if len(pending) >= limit:
                    break

        fill()
        while pending:
            future = next(completed)
            task = pending.pop(future.key)
            self._futures.pop(future.key, None)
            try:
                outcome = future.result()
            except Exception as exc:  # the worker died, or the result could not come back
                outcome = RunOutcome(task, error=f"dask: {type(exc).__name__}: {' '.join(str(exc).split())}")
            future.release()
            yield outcome
            fill()
