"""Start an ArduPilot SITL binary for a test or a benchmark, and make sure it is stopped.

The binaries are never part of this repository: `ARDUPILOT_SITL` (arducopter) and
`ARDUPLANE_SITL` (arduplane) name them, and without them a caller skips with one line.
Each run gets a fresh scratch directory (SITL writes eeprom.bin and logs in its cwd), the
firmware's own default parameters, a wiped storage (`-w`) and a free instance number.

A SITL that does not get enough CPU latches "PreArm: Internal errors 0x100000 flow_of_ctrl"
and never arms; a watcher on the vehicle's second MAVLink port notices that text so the
caller fails with that reason instead of a timeout somewhere downstream.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from pymavlink import mavutil

HOME = "0.29,36.90,1800,0"  # lat, lon, alt AMSL, heading: the network our missions cover
ENV_BINARY = {"copter": "ARDUPILOT_SITL", "plane": "ARDUPLANE_SITL"}
MODEL = {"copter": "+", "plane": "plane"}
PARAM_FILE = {"copter": "copter.parm", "plane": "plane.parm"}
STARVED = "flow_of_ctrl"  # AP_InternalError: the main loop did not keep its rate
DEFAULT_SPEEDUP = 10.0
STARVED_TEXT = re.compile(r"Internal errors? 0x[0-9a-f]+.*" + STARVED, re.IGNORECASE)


class SitlUnavailable(Exception):
    """No binary or no defaults: the caller skips (one line), it is not a failure."""


class SitlFailed(Exception):
    """The firmware ran but could not serve: exited early, never listened, or starved."""


def binary_for(kind: str) -> Path:
    """The SITL binary named by ARDUPILOT_SITL / ARDUPLANE_SITL, or SitlUnavailable."""
    var = ENV_BINARY[kind]
    value = os.environ.get(var)
    if not value:
        raise SitlUnavailable(f"{var} is not set (path to the {kind} SITL binary)")
    path = Path(value)
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise SitlUnavailable(f"{var}={value} is not an executable file")
    return path


def defaults_for(kind: str, binary: Path) -> Path:
    """The firmware's default params: ARDUPILOT_DEFAULTS (a file, or a directory holding
    copter.parm / plane.parm), else the source tree the binary was built in
    (<src>/build/sitl/bin/<binary> -> <src>/Tools/autotest/default_params/copter.parm, and
    for the plane Tools/autotest/models/plane.parm, where sim_vehicle.py takes it from)."""
    name = PARAM_FILE[kind]
    override = os.environ.get("ARDUPILOT_DEFAULTS")
    if override:
        path = Path(override)
        path = path / name if path.is_dir() else path
        if not path.is_file():
            raise SitlUnavailable(f"ARDUPILOT_DEFAULTS={override}: no {name} there")
        return path
    autotest = binary.resolve().parents[3] / "Tools" / "autotest"
    for folder in ("default_params", "models"):
        if (autotest / folder / name).is_file():
            return autotest / folder / name
    raise SitlUnavailable(f"no {name} under {autotest}/default_params or /models; set ARDUPILOT_DEFAULTS")


def base_port(instance: int) -> int:
    return 5760 + 10 * instance


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def candidate_instances() -> list[int]:
    """SITL_INSTANCES="4,5" restricts the instance numbers tried (shared machines)."""
    text = os.environ.get("SITL_INSTANCES", "")
    if text.strip():
        return [int(part) for part in text.split(",") if part.strip()]
    return list(range(4, 40))


def free_instance(candidates: Iterable[int] | None = None) -> int:
    """The first instance whose serial ports (base, +2, +3) are all free."""
    for instance in candidates if candidates is not None else candidate_instances():
        if all(_port_free(base_port(instance) + k) for k in (0, 2, 3)):
            return instance
    raise SitlFailed("no free SITL instance (all TCP ports 5760+10*I taken)")


@dataclass
class Sitl:
    """One running SITL; `connection` is what a ground station opens (tcp:127.0.0.1:PORT)."""

    kind: str
    binary: Path
    speedup: float = DEFAULT_SPEEDUP
    instance: int | None = None
    extra_args: tuple[str, ...] = ()
    workdir: Path | None = None
    process: subprocess.Popen | None = None
    texts: list[str] = field(default_factory=list)  # every STATUSTEXT the watcher heard
    _output: list[str] = field(default_factory=list)
    _stop: threading.Event = field(default_factory=threading.Event)
    _threads: list[threading.Thread] = field(default_factory=list)
    _listening: threading.Event = field(default_factory=threading.Event)

    @property
    def port(self) -> int:
        assert self.instance is not None
        return base_port(self.instance)

    @property
    def connection(self) -> str:
        return f"tcp:127.0.0.1:{self.port}"

    def command(self, defaults: Path) -> list[str]:
        return [str(self.binary), "--model", MODEL[self.kind], "-w", "--speedup", f"{self.speedup:g}",
                "-I", str(self.instance), "--home", HOME, "--defaults", str(defaults), *self.extra_args]

    def start(self, listen_timeout_s: float = 60.0) -> Sitl:
        defaults = defaults_for(self.kind, self.binary)
        if self.instance is None:
            self.instance = free_instance()
        self.workdir = Path(tempfile.mkdtemp(prefix=f"sitl-{self.kind}-"))
        self.process = subprocess.Popen(self.command(defaults), cwd=self.workdir, stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True,
                                        start_new_session=True)
        self._spawn(self._read_output)
        if not self._listening.wait(listen_timeout_s) or self.process.poll() is not None:
            self._threads[0].join(1)  # the reader's last lines, "(exited with status N)"
            tail = " | ".join(self._output[-5:])
            self.stop()
            raise SitlFailed(f"{self.binary.name} did not listen on TCP {self.port} "
                             f"within {listen_timeout_s:g} s: {tail}")
        self._spawn(self._watch_texts)
        return self

    def _spawn(self, target) -> None:
        thread = threading.Thread(target=target, daemon=True, name=f"sitl-{self.kind}-{target.__name__}")
        thread.start()
        self._threads.append(thread)

    def _read_output(self) -> None:
        """SITL prints "Waiting for connection" once SERIAL0 listens (it boots on connect)."""
        assert self.process is not None and self.process.stdout is not None
        for line in self.process.stdout:
            self._output.append(line.rstrip())
            del self._output[:-200]
            if "Waiting for connection" in line:
                self._listening.set()
        self._output.append(f"(exited with status {self.process.wait()})")
        self._listening.set()  # wakes start() so it can say the process ended

    def _watch_texts(self) -> None:
        """Listen on SERIAL2 (base+3) as a second ground station (system 254) for STATUSTEXT.
        It connects once SITL has booted past SERIAL0; a 1 Hz heartbeat keeps the channel active."""
        conn = None
        while not self._stop.is_set() and conn is None:
            try:
                conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{self.port + 3}", source_system=254,
                                                  source_component=191, retries=0, autoreconnect=False)
            except OSError:
                conn = None
                self._stop.wait(0.2)
        if conn is None:
            return
        last = 0.0
        try:
            while not self._stop.is_set():
                if time.monotonic() - last >= 1.0:
                    conn.mav.heartbeat_send(6, 8, 0, 0, 0)
                    last = time.monotonic()
                msg = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
                if msg is not None:
                    self.texts.append(msg.text)
        except (OSError, ConnectionError):
            pass
        finally:
            conn.close()

    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def starved(self) -> str | None:
        """The firmware's own words if it latched the flow-of-control internal error."""
        return next((text for text in self.texts if STARVED_TEXT.search(text)), None)

    def check(self) -> None:
        """Raise SitlFailed if the firmware starved or exited under the caller."""
        text = self.starved()
        if text is not None:
            raise SitlFailed(f"SITL starved at speedup {self.speedup:g} on this machine: {text!r}")
        if self.process is not None and self.process.poll() is not None:
            tail = " | ".join(self._output[-5:])
            raise SitlFailed(f"{self.binary.name} exited with status {self.process.returncode}: {tail}")

    def stop(self) -> None:
        """Kill the whole process group (SITL may fork), then remove the scratch directory."""
        self._stop.set()
        for thread in self._threads[1:]:  # the watcher first: it must not read a dying socket
            thread.join(5)
        if self.process is not None and self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(10)
        for thread in self._threads[:1]:
            thread.join(5)
        if self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> Sitl:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def speedup_from_env(default: float = DEFAULT_SPEEDUP) -> float:
    """SITL_SPEEDUP overrides the speedup this machine is known to hold."""
    text = os.environ.get("SITL_SPEEDUP")
    return float(text) if text else default


@contextlib.contextmanager
def running_sitl(kind: str, speedup: float | None = None, **kwargs) -> Iterator[Sitl]:
    """Start, yield, stop; SitlUnavailable when the binary or its defaults are missing."""
    sitl = Sitl(kind, binary_for(kind), speedup=speedup if speedup is not None else speedup_from_env(),
                **kwargs)
    with sitl:
        yield sitl
