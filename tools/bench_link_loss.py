"""How soon the link sees a vehicle go and come back, over UDP and TCP, as a flight needs it.

    python tools/bench_link_loss.py                  # udp and tcp, 6 trials each
    python tools/bench_link_loss.py --links tcp --trials 10 --down 4

One link (`uavmon.mavlink.Vehicle`, heartbeat timeout 3 s) stays open to a mock ArduPilot
(in this process, sped up 10x) on a fixed port. Each trial stops the vehicle (its process
gone: a TCP peer closes), keeps it away `--down` seconds, then starts a fresh one on the same
port, and measures: wall seconds from the stop to the link's `on_lost` (the dead vehicle's
clock stops, so this is the wall-clock fallback: expect about 3 s), whether that came while
the vehicle was still away, seconds from the restart to `on_regained`, whether it reported
the reboot, and any line the link printed on stdout (which is for results). Run it beside
nothing else: a loaded machine stretches every figure.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sitl_mock import MockVehicle, free_tcp_port, free_udp_port
from uavmon.mavlink import Vehicle

HEARTBEAT_TIMEOUT_S = 3.0
WAIT_S = 20.0


@dataclass
class Trial:
    lost_after_s: float | None  # from the stop (None: never seen)
    lost_while_away: bool
    back_after_s: float | None  # from the restart
    rebooted: bool | None


class Watch:
    """The link's own word on the vehicle going and coming back, with wall times."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.lost_at: float | None = None
        self.back_at: float | None = None
        self.rebooted: bool | None = None
        self.lost, self.back = threading.Event(), threading.Event()
        vehicle.link.on_lost(self._on_lost)
        vehicle.link.on_regained(self._on_regained)

    def _on_lost(self) -> None:
        self.lost_at = time.monotonic()
        self.lost.set()

    def _on_regained(self, rebooted: bool) -> None:
        self.back_at, self.rebooted = time.monotonic(), rebooted
        self.back.set()

    def reset(self) -> None:
        self.lost_at = self.back_at = self.rebooted = None
        self.lost.clear()
        self.back.clear()


def start(link: str, port: int) -> MockVehicle:
    return MockVehicle(links=[f"{link}in:127.0.0.1:{port}"], autopilot="ardupilot", speedup=10).start()


def run_trials(link: str, trials: int, down_s: float) -> tuple[list[Trial], int]:
    """The trials on one link, and the lines printed on stdout meanwhile."""
    port = free_tcp_port() if link == "tcp" else free_udp_port()
    connect = f"tcp:127.0.0.1:{port}" if link == "tcp" else f"udpout:127.0.0.1:{port}"
    printed = io.StringIO()
    mock = start(link, port)
    results: list[Trial] = []
    try:
        vehicle = Vehicle.connect(connect, timeout_s=10, heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S)
        watch = Watch(vehicle)
        try:
            with contextlib.redirect_stdout(printed):
                for _ in range(trials):
                    vehicle.wait_until(lambda s: vehicle.link.clock.rate() is not None, 10, "its speedup")
                    watch.reset()
                    mock.stop()
                    stopped = time.monotonic()
                    watch.lost.wait(down_s)
                    lost_while_away = watch.lost.is_set()
                    time.sleep(max(0.0, down_s - (time.monotonic() - stopped)))
                    mock = start(link, port)
                    restarted = time.monotonic()
                    watch.back.wait(WAIT_S)
                    results.append(Trial(
                        None if watch.lost_at is None else watch.lost_at - stopped, lost_while_away,
                        None if watch.back_at is None else watch.back_at - restarted, watch.rebooted))
        finally:
            vehicle.close()
    finally:
        mock.stop()
    return results, len(printed.getvalue().splitlines())


def spread(values: list[float | None]) -> str:
    seen = [v for v in values if v is not None]
    if not seen:
        return "never"
    missing = len(values) - len(seen)
    text = f"{statistics.median(seen):.2f} [{min(seen):.2f}, {max(seen):.2f}]"
    return text + (f" ({missing} never)" if missing else "")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", nargs="+", choices=("udp", "tcp"), default=["udp", "tcp"])
    parser.add_argument("--trials", type=int, default=6)
    parser.add_argument("--down", type=float, default=5.0, help="seconds the vehicle stays away")
    args = parser.parse_args(argv)
    if args.trials < 1 or not args.down > HEARTBEAT_TIMEOUT_S:
        parser.error(f"--trials must be >= 1 and --down > {HEARTBEAT_TIMEOUT_S:g} s (the heartbeat timeout)")
    print(f"heartbeat timeout {HEARTBEAT_TIMEOUT_S:g} s, away {args.down:g} s, {args.trials} trials; "
          "seconds: median [min, max]")
    print(f"{'link':<5} {'lost after stop':<24} {'lost while away':<16} {'back after restart':<24} "
          f"{'reboot told':<12} stdout lines")
    for link in args.links:
        trials, printed = run_trials(link, args.trials, args.down)
        away = sum(t.lost_while_away for t in trials)
        told = sum(bool(t.rebooted) for t in trials)
        print(f"{link:<5} {spread([t.lost_after_s for t in trials]):<24} {f'{away}/{len(trials)}':<16} "
              f"{spread([t.back_after_s for t in trials]):<24} {f'{told}/{len(trials)}':<12} {printed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
