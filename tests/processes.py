"""Programs the tests run as a user does: `python -m sitl_mock`, `uavmon-fly`, their output.

One place for what the end-to-end tests share: the environment a child process needs to
import this checkout, the mock vehicle started as its CLI (it prints where it listens on its
first line), and waits on the lines a program writes, woken by the line itself rather than
by a clock.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from sitl_mock.raw_gcs import RawGcs

REPO_ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
LISTENS_ON = re.compile(r" on (\S+(?:, \S+)*) \(")  # its first line: "... on udpin:H:P, tcpin:H:P ("


def python_module(module: str, *args: str) -> list[str]:
    """The command line of `python -m module args...` with this interpreter."""
    return [sys.executable, "-m", module, *args]


class Process:
    """A child process whose stderr lines are collected, with their arrival times, as they come."""

    def __init__(self, module: str, *args: str, stdout: int | None = subprocess.PIPE) -> None:
        self.popen = subprocess.Popen(python_module(module, *args), cwd=REPO_ROOT, env=ENV, text=True,
                                      stdout=stdout, stderr=subprocess.PIPE)
        self.lines: list[tuple[float, str]] = []
        self._new_line = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stderr is not None
        for line in self.popen.stderr:
            with self._new_line:
                self.lines.append((time.monotonic(), line.rstrip("\n")))
                self._new_line.notify_all()
        with self._new_line:  # the end of the output wakes a waiter too
            self._new_line.notify_all()

    def wait_match(self, pattern: str, timeout_s: float = 30.0) -> tuple[float, re.Match]:
        """When the first stderr line matching `pattern` came, and the match; woken by each new
        line (an AssertionError if none came within `timeout_s` or the output ended)."""
        regex = re.compile(pattern)

        def found() -> tuple[float, re.Match] | None:
            return next(((at, m) for at, line in self.lines if (m := regex.search(line))), None)

        with self._new_line:
            self._new_line.wait_for(lambda: found() is not None or not self._reader.is_alive(), timeout_s)
            hit = found()
        if hit is None:
            raise AssertionError(f"no line matching {pattern!r}: {self.stderr()[-2000:]}")
        return hit

    def wait_line(self, pattern: str, timeout_s: float = 30.0) -> float:
        """When the first stderr line matching `pattern` came (see `wait_match`)."""
        return self.wait_match(pattern, timeout_s)[0]

    def finish(self, timeout_s: float = 90.0) -> tuple[int, str, str]:
        """Wait for the end; its exit status, stdout and stderr."""
        out = self.popen.stdout.read() if self.popen.stdout is not None else ""
        self.popen.wait(timeout_s)
        self._reader.join(5)
        return self.popen.returncode, out, self.stderr()

    def stderr(self) -> str:
        with self._new_line:
            return "\n".join(line for _, line in self.lines)

    def kill(self, sig: int = signal.SIGTERM) -> None:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
            self.popen.wait(10)


class MockProcess(Process):
    """`python -m sitl_mock ARGS` as a user starts it; `addresses` are the links it printed."""

    def __init__(self, *args: str) -> None:
        super().__init__("sitl_mock", *args)
        assert self.popen.stdout is not None
        self.first_line = self.popen.stdout.readline()
        found = LISTENS_ON.search(self.first_line)
        if not found:
            self.kill()
            raise AssertionError(f"the mock did not say where it listens: {self.first_line!r}")
        self.addresses = found.group(1).split(", ")

    def ports(self) -> list[int]:
        return [int(address.rsplit(":", 1)[1]) for address in self.addresses]

    def connect_strings(self) -> list[str]:
        """What a ground station opens to reach each link (it listens: we send first)."""
        return [address.replace("udpin:", "udpout:").replace("tcpin:", "tcp:") for address in self.addresses]


@contextlib.contextmanager
def mock_and_gcs(*args: str) -> Iterator[RawGcs]:
    """The mock on one `udpin` link (with `args`) and a bare ground station on it that has not
    waited for anything yet (the vehicle may still be booting)."""
    mock = MockProcess("--link", "udpin:127.0.0.1:0", *args)
    gcs = None
    try:
        gcs = RawGcs(mock.ports()[0], wait_booted=False)
        yield gcs
    finally:
        if gcs is not None:
            gcs.close()
        mock.kill()
