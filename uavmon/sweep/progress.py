"""The sweep's progress on stderr: a bar with counts, failures and ETA on a terminal, and the
failed runs' lines above it (capped, the rest are in failures.csv). Off a terminal only the
lines are printed, so logs stay readable."""

from __future__ import annotations

from typing import Any

MAX_FAILURE_LINES = 10


class SweepProgress:
    def __init__(self, total: int, done: int, bar: bool = True, prog: str = "uavmon sweep") -> None:
        from rich.console import Console

        self.console = Console(stderr=True)
        self.bar = bar and self.console.is_terminal
        self.prog = prog
        self.total, self.done, self.failed = total, done, 0
        self._bar: Any = None
        self._task: Any = None

    def __enter__(self) -> SweepProgress:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._bar = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
                             TextColumn("{task.fields[failed]} failed"), TimeElapsedColumn(),
                             TextColumn("ETA"), TimeRemainingColumn(), console=self.console,
                             disable=not self.bar)
        self._bar.start()
        self._task = self._bar.add_task("sweep", total=self.total, completed=self.done, failed=0)
        return self

    def __exit__(self, *_: object) -> None:
        self._bar.stop()

    def advance(self, failure: str | None = None) -> None:
        """One run finished; `failure` is its line when it failed."""
        self.done += 1
        if failure is not None:
            self.failed += 1
            if self.failed <= MAX_FAILURE_LINES:
                self.note(f"{self.prog}: run failed: {failure}")
            elif self.failed == MAX_FAILURE_LINES + 1:
                self.note(f"{self.prog}: more runs failed; all are listed in failures.csv")
        self._bar.update(self._task, completed=self.done, failed=self.failed)

    def note(self, line: str) -> None:
        self.console.print(line, markup=False, highlight=False, soft_wrap=True)
