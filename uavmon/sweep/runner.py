"""The sweep loop: hand the runs not yet done to an executor and keep each result as it lands.

Every outcome is recorded at once (journal line first), the files are rewritten when due
(`SweepStore.flush_due`), and however the loop ends — all done, Ctrl-C, an error — the
store is closed, so the directory always holds a valid table of what has finished.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass

from uavmon.sweep.executors import Executor
from uavmon.sweep.progress import SweepProgress
from uavmon.sweep.store import SweepStore

COMPLETE, FAILED, INTERRUPTED = "complete", "failed", "interrupted"


@dataclass
class SweepReport:
    state: str  # complete (every run done), failed (some runs failed), interrupted (Ctrl-C)
    ran: int  # runs finished in this session
    failed: int
    resumed: int  # runs found done in the directory
    seconds: float


def run_sweep(store: SweepStore, executor: Executor, bar: bool = True) -> SweepReport:
    """Run what `store` still lacks on `executor`; `bar` shows the progress bar on a terminal."""
    todo = store.todo()
    start = time.perf_counter()
    ran = 0
    state = "error"  # an exception other than Ctrl-C leaves this in the manifest
    interrupts = _Interrupts()
    try:
        with interrupts, executor, SweepProgress(store.spec.n_runs, store.resumed, bar) as progress:
            store.begin(executor.description)
            for outcome in executor.run(todo):
                with interrupts.deferred():
                    failure = store.record(outcome)
                for k in range(store.recorded):
                    ran += 1
                    progress.advance(None if failure is None or k else failure.line())
                if store.flush_due():
                    store.flush()
        state = FAILED if store.failures else COMPLETE
    except KeyboardInterrupt:
        state = INTERRUPTED
    finally:
        store.close(state)
    return SweepReport(state, ran, len(store.failures), store.resumed, time.perf_counter() - start)



class _Interrupts:
    """Ctrl-C as KeyboardInterrupt, except inside `deferred()`, where it waits for the block's end:
    a run is then either in both the journal and the tables, or in neither."""

    def __init__(self) -> None:
        self._critical = False
        self._pending = False
        self._previous: object = None

    def __enter__(self) -> None:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)

    def __exit__(self, *_: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)  # type: ignore[arg-type]

    def _handle(self, signum: int, frame: object) -> None:
        if self._critical:
            self._pending = True
        else:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        self._critical = True
        try:
            yield
        finally:
            self._critical = False
            if self._pending:
                self._pending = False
                raise KeyboardInterrupt
