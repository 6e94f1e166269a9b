"""`uavmon-fly --mock`'s vehicle: `python -m sitl_mock` in a process of its own.

A process, like a SITL, so the vehicle's simulation runs on its own core and never competes
with the loop for the interpreter lock (at a 5000x speedup a millisecond of the loop's
latency is five seconds of the vehicle's time). It gets its own session, so a Ctrl-C at the
terminal reaches only uavmon-fly, which then stops it; and on Linux it is told to stop if
uavmon-fly dies without doing so.

The vehicle serves two free loopback UDP ports: the ground station's link and a companion
link (denser streams) for the simulated cluster heads; and one more link for each watching
ground station (`--gcs`, `uavmon.cli.gcs_links`), each with replies of its own, as a real
autopilot's telemetry ports have. The key, if any, reaches it in a private temporary file,
never on its command line.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass

from uavmon.errors import BadInput, OperationFailed, UavmonError

START_TIMEOUT_S = 20.0
STOP_TIMEOUT_S = 5.0
_ADDRESSES = re.compile(r" on (\S+(?:, \S+)*) \(")
_BAD_LINK = "sitl_mock: error: --link "  # how the mock refuses a link it cannot open (exit 2)


@dataclass(frozen=True)
class MockSpec:
    autopilot: str
    speedup: float
    home: tuple[float, float, float]
    companion_stream_hz: float
    signing_key: bytes | None = None
    gcs_links: tuple[str, ...] = ()  # extra links for watching ground stations, the vehicle's side
    battery: tuple[float, float, float] | None = None  # the pack: Wh, W cruising, W holding


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """Linux: SIGTERM this process when its parent goes (PR_SET_PDEATHSIG)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class MockProcess:
    """A running mock vehicle; `gcs_address` and `companion_address` are where it listens."""

    def __init__(self, spec: MockSpec) -> None:
        self.spec = spec
        self._tmp = tempfile.TemporaryDirectory(prefix="uavmon-mock-")
        lat, lon, alt = spec.home
        command = [sys.executable, "-m", "sitl_mock", "--autopilot", spec.autopilot,
                   "--speedup", repr(spec.speedup), "--home", f"{lat!r},{lon!r},{alt!r}",
                   "--link", "udpin:127.0.0.1:0"]
        for link in spec.gcs_links:  # opened in this order, before the companion link
            command += ["--link", link]
        if spec.battery is not None:
            command += ["--battery", ",".join(repr(float(x)) for x in spec.battery)]
        command += ["--companion-link", "udpin:127.0.0.1:0",
                   "--companion-stream-hz", repr(spec.companion_stream_hz)]
        if spec.signing_key is not None:
            key_file = os.path.join(self._tmp.name, "key")
            fd = os.open(key_file, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "w") as handle:
                handle.write(spec.signing_key.hex() + "\n")
            command += ["--signing-key-file", key_file]
        self._stderr = open(os.path.join(self._tmp.name, "stderr"), "w+b")  # noqa: SIM115
        preexec = _die_with_parent if sys.platform.startswith("linux") else None
        try:
            self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=self._stderr,
                                            stdin=subprocess.DEVNULL, start_new_session=True,
                                            preexec_fn=preexec)
        except OSError as exc:
            self._cleanup()
            raise OperationFailed(f"cannot start the mock vehicle: {exc}") from exc
        try:
            self.gcs_address, self.watch_addresses, self.companion_address = self._read_addresses()
        except BaseException:
            self.stop()
            raise

    def _read_addresses(self) -> tuple[str, list[str], str]:
        line: list[bytes] = []
        reader = threading.Thread(target=lambda: line.append(self.process.stdout.readline()), daemon=True)
        reader.start()
        reader.join(START_TIMEOUT_S)
        text = line[0].decode("utf-8", "replace") if line else ""
        match = _ADDRESSES.search(text)
        if match is None:
            raise self._start_failure()
        addresses = match.group(1).split(", ")
        expected = 2 + len(self.spec.gcs_links)
        if len(addresses) != expected:
            raise OperationFailed(f"the mock vehicle reported {len(addresses)} links, expected {expected}")
        return addresses[0], addresses[1:-1], addresses[-1]

    def _start_failure(self) -> UavmonError:
        """Why the mock did not start; a `--gcs` link it could not open (a port in use, a host
        it cannot bind) is the user's input, so it is reported as such (exit 2)."""
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(STOP_TIMEOUT_S)
        why = self._why()
        if self.process.returncode == 2 and why.startswith(_BAD_LINK):
            detail = why[len(_BAD_LINK):]
            if any(detail.startswith(f"{link}:") for link in self.spec.gcs_links):
                return BadInput(f"--gcs {detail}")
        return OperationFailed(f"the mock vehicle did not start: {why or 'no answer'}")

    def describe_watchers(self) -> str:
        """`; watching ground stations' link(s) ...` for the start line, or nothing."""
        if not self.watch_addresses:
            return ""
        return f"; watching ground stations' link(s) {', '.join(self.watch_addresses)}"

    def _why(self) -> str:
        with contextlib.suppress(OSError, ValueError):
            self._stderr.seek(0)
            lines = self._stderr.read().decode("utf-8", "replace").strip().splitlines()
            return lines[-1] if lines else ""
        return ""

    @staticmethod
    def connect_string(address: str) -> str:
        """The ground station's side of one of the vehicle's `udpin:HOST:PORT` links."""
        _, host, port = address.split(":")
        return f"udpout:{host}:{port}"

    @property
    def running(self) -> bool:
        return self.process.poll() is None

    def stop(self) -> None:
        """Stop the vehicle (SIGTERM, then SIGKILL if it hangs) and remove its files."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(STOP_TIMEOUT_S)
        if self.process.stdout is not None:
            self.process.stdout.close()
        self._cleanup()

    def _cleanup(self) -> None:
        with contextlib.suppress(OSError):
            self._stderr.close()
        self._tmp.cleanup()

    def __enter__(self) -> MockProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
