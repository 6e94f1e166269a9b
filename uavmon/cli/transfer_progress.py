"""Progress and status lines on stderr for commands that talk to a vehicle.

Results go to stdout; everything about getting there goes to stderr, so `uavmon mission
download ... > list.txt` stays clean. On a terminal the progress line rewrites itself; in a
log (not a tty) it is written once, when the transfer ends, to keep logs short.
"""

from __future__ import annotations

import sys


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


class ProgressLine:
    """`progress(done, total)` callback that shows "label: done/total" on stderr."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.done = 0
        self.total = 0
        self._tty = sys.stderr.isatty()

    def __call__(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        if self._tty:
            print(f"\r{self.label}: {done}/{total}", end="", file=sys.stderr, flush=True)

    def finish(self) -> None:
        if self._tty:
            print(file=sys.stderr, flush=True)
        else:
            say(f"{self.label}: {self.done}/{self.total}")
