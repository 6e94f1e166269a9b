"""How a watching ground station fares mid-flight: `uavmon-fly --mock --gcs udpout:...` with the
pymavlink watcher of `sitl_mock.watching_gcs` reading the mission N times while uavmon flies.

    python tools/bench_gcs_watch.py                  # 10 reads at 500x and at 5000x

Prints, per speedup, how many reads the vehicle refused (ArduPilot refuses a read while an
upload, uavmon's next leg, is in progress), the median and longest read, and whether the
flight was still on when the reads were done and ended with exit status 0.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}

from sitl_mock.watching_gcs import ARDUCOPTER_AUTO, ARMED, Watcher  # noqa: E402


def measure(speedup: str, reads: int) -> str:
    hours = str(max(4, int(float(speedup) / 250)))  # long enough to outlast the reads
    watcher = Watcher("udpin:127.0.0.1:0")
    flight = subprocess.Popen(
        [sys.executable, "-m", "uavmon.cli.fly", "--mock", "--dataset", "zebra:animals=100", "--hours", hours,
         "--area-km", "10", "--speedup", speedup, "--quiet", "--gcs", f"udpout:127.0.0.1:{watcher.port}"],
        cwd=REPO_ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        watcher.expect("a heartbeat armed in AUTO", lambda m: m.get_type() == "HEARTBEAT"
                       and m.custom_mode == ARDUCOPTER_AUTO and m.base_mode & ARMED)
        took = []
        for _ in range(reads):
            start = time.monotonic()
            watcher.download_mission()
            took.append(time.monotonic() - start)
        on = flight.poll() is None
        flight.wait()
    finally:
        if flight.poll() is None:
            flight.terminate()
            flight.wait()
        watcher.close()
    median_ms, longest_ms = statistics.median(took) * 1000, max(took) * 1000
    return (f"{speedup}x: {reads} reads, {watcher.denied} refused, median {median_ms:.1f} ms, longest "
            f"{longest_ms:.1f} ms; flight still on after them: {on}; exit {flight.returncode}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speedups", default="500,5000")
    parser.add_argument("--reads", type=int, default=10)
    args = parser.parse_args()
    for speedup in args.speedups.split(","):
        print(measure(speedup, args.reads), flush=True)


if __name__ == "__main__":
    main()
