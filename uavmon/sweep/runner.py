"""The sweep loop: hand the runs not yet done to an executor and keep each result as it lands.

Every outcome is recorded at once (journal line first), the files are rewritten when due
(`SweepStore.flush_due`), and however the loop ends — all done, Ctrl-C, an error — the
store is closed, so the directory always holds a valid table of what has finished.
"""

from __future__ import annotations

import time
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
    try:
        with executor, SweepProgress(store.spec.n_runs, store.resumed, bar) as progress:
            store.begin(executor.description)
            for outcome in executor.run(todo):
                failure = store.record(outcome)
                ran += 1
                progress.advance(None if failure is None else failure.line())
                if store.flush_due():
                    store.flush()
        state = FAILED if store.failures else COMPLETE
    except KeyboardInterrupt:
        state = INTERRUPTED
    finally:
        store.close(state)
    return SweepReport(state, ran, len(store.failures), store.resumed, time.perf_counter() - start)

