"""`uavmon-fly`'s progress on stderr: simulated time, cells visited, VoI so far, idle time.

A live rich bar on a terminal; elsewhere (a pipe, a log file) one plain line per run at its
end, so a log stays readable. Results go to stdout either way.
"""

from __future__ import annotations

import sys

from uavmon.fly.records import FlightProgress


class FlyProgress:
    """One display for all the runs of one invocation (a context manager)."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self.live = enabled and sys.stderr.isatty()
        self._progress = None
        self._task = None
        self._label = ""

    def __enter__(self) -> FlyProgress:
        if self.live:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._progress = Progress(
                TextColumn("{task.description}"), BarColumn(),
                TextColumn("{task.completed:.1f}/{task.total:.0f} h"),
                TextColumn("{task.fields[status]}"), TimeElapsedColumn(),
                console=Console(stderr=True), transient=False)
            self._progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()

    def say(self, text: str) -> None:
        if not self.enabled:
            return
        if self._progress is not None:
            self._progress.console.print(text, markup=False, highlight=False)
        else:
            print(text, file=sys.stderr, flush=True)

    def begin_run(self, label: str, horizon_h: float) -> None:
        self._label = label
        if self._progress is not None:
            self._task = self._progress.add_task(label, total=horizon_h, status="taking off")

    def update(self, p: FlightProgress) -> None:
        if self._progress is None or self._task is None:
            return
        status = (f"{p.visits} cells visited, {p.events} events, VoI {p.voi:.1f}, "
                  f"idle {p.idle_s:.0f} s")
        if p.flights > 1:
            status += f", flight {p.flights}, {p.ground_s / 60:.0f} min on the ground"
        self._progress.update(self._task, completed=p.flight_s / 3600.0, status=status)

    def end_run(self, summary: str) -> None:
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, status=summary)
            self._task = None
        elif self.enabled:
            print(f"{self._label}: {summary}", file=sys.stderr, flush=True)
