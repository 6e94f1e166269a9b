"""Benchmark: mission files and the grid <-> WGS84 conversions behind them.

    python tools/bench_mission_files.py [--repeat 5]

Prints, for the largest mission ArduPilot stores (649 items, a 6-cycle TSP on a 4x4 grid
plus a 25x25 grid's cells for the GIS formats), the best-of-N time to write and to read it
back in each format, and the throughput of LocalFrame's ENU -> WGS84 -> ENU round trip.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from uavmon.geo import DEFAULT_ORIGIN, LocalFrame, NetworkArea
from uavmon.mission.builder import MissionOptions, build_mission
from uavmon.mission.files import FORMATS, read_mission, write_mission
from uavmon.model.grid import Grid
from uavmon.planners.tour import closed_tour


def best_of(repeat: int, fn) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def largest_mission():
    area = NetworkArea.at(Grid.square(25, 100_000.0), *DEFAULT_ORIGIN)
    tour = closed_tour(area.grid, 0)
    cells = (tour * 2)[:646]  # takeoff + speed + 646 waypoints + RTL = 649 items
    return build_mission(cells, area, MissionOptions(hold_s=60.0, accept_radius_m=20.0))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    mission = largest_mission()
    print(f"mission: {len(mission.items)} items, {len(mission.cells)} grid cells, best of {repeat}")
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in FORMATS.values():
            path = Path(tmp) / f"m{fmt.extensions[0]}"
            t_write = best_of(repeat, lambda p=path: write_mission(p, mission))
            t_read = best_of(repeat, lambda p=path: read_mission(p))
            assert read_mission(path).items == mission.items
            print(f"  {fmt.name:9s} write {t_write * 1e3:7.1f} ms  read {t_read * 1e3:7.1f} ms  "
                  f"{path.stat().st_size / 1024:7.1f} KiB")
    frame = LocalFrame(*DEFAULT_ORIGIN)
    rng = np.random.default_rng(0)
    n = 1_000_000
    e, north = rng.uniform(-50_000, 50_000, n), rng.uniform(-50_000, 50_000, n)
    t = best_of(repeat, lambda: frame.to_en(*frame.to_latlon(e, north)))
    e2, n2 = frame.to_en(*frame.to_latlon(e, north))
    error_um = np.max(np.hypot(e2 - e, n2 - north)) * 1e6
    print(f"  ENU -> WGS84 -> ENU: {n / t / 1e6:.2f} M points/s, max error {error_um:.3f} um")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
