"""MAVProxy, driven on stdin as an operator would: `wp load FILE` then `wp list` round-trips."""

from __future__ import annotations

import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from sitl_mock import MockVehicle
from uavmon.mavlink.wire import mavlink


def mavwp():  # imported after uavmon.mavlink.wire, so pymavlink is already on MAVLink 2
    from pymavlink import mavwp as module

    return module


def write_waypoints(path: Path, home: tuple[float, float, float]) -> list[tuple]:
    """A QGC WPL 110 file written by pymavlink's own mission writer."""
    loader = mavwp().MAVWPLoader()
    lat, lon, alt = home
    rows = [(0, 16, 0.0, lat, lon, alt), (3, 22, 0.0, lat, lon, 20.0)]
    rows += [(3, 16, 2.0, lat + 0.0002 * i, lon + 0.0001 * i, 25.0) for i in range(2, 9)]
    for seq, (frame, command, p1, la, lo, z) in enumerate(rows):
        loader.add(mavlink.MAVLink_mission_item_message(1, 1, seq, frame, command, int(seq == 0), 1, p1,
                                                        0, 0, 0, la, lo, z))
    loader.save(str(path))
    return rows


class Console:
    """MAVProxy's stdout, line by line, so the test can wait for what it prints."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line)

    def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, text: str, timeout: float = 15.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            self.seen.append(line)
            if text in line:
                return line
        raise AssertionError(f"MAVProxy never printed {text!r}; it printed:\n{''.join(self.seen[-30:])}")


@pytest.mark.timeout(60)
@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.slow
def test_mavproxy_wp_load_then_wp_list_gives_the_file_back(flavour: str, tmp_path: Path) -> None:
    with MockVehicle(autopilot=flavour, speedup=10) as v:
        mission_file = tmp_path / "survey.waypoints"
        rows = write_waypoints(mission_file, v.home)
        proc = subprocess.Popen(
            [sys.executable, "-m", "MAVProxy.mavproxy", "--master", f"udpout:127.0.0.1:{v.port()}",
             "--state-basedir", str(tmp_path / "state"), "--default-modules", "wp"],
            cwd=tmp_path, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        console = Console(proc)
        try:
            console.expect("online system 1")
            console.send(f"wp load {mission_file}")
            console.expect("MISSION_ACK: TYPE_MISSION: ACCEPTED")
            assert len(v.mission_items()) == len(rows)
            console.send("wp list")
            saved = console.expect(f"Saved {len(rows)} waypoints to")
            console.send("exit")
            assert proc.stdin is not None
            proc.stdin.close()  # MAVProxy's input loop ends on EOF
            proc.wait(timeout=15)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        listed = mavwp().MAVWPLoader()
        listed.load(saved.split(" to ", 1)[1].strip())
        assert listed.count() == len(rows)
        for seq, (frame, command, p1, lat, lon, z) in enumerate(rows):
            got = listed.wp(seq)
            assert (got.frame, got.command, got.param1) == (frame, command, p1)
            # MAVProxy turns the file's degrees into int 1e7 by truncation: within 1e-7 deg
            assert got.x == pytest.approx(lat, abs=2e-7) and got.y == pytest.approx(lon, abs=2e-7)
            assert got.z == pytest.approx(z, abs=0.01)
