"""Benchmark the traces layer: reading Movebank CSVs, generating and projecting synthetic data.

    python tools/bench_traces.py            # reader + default datasets + the 1,000-animal scale run
    python tools/bench_traces.py --quick    # without the scale run

The scale run (1,000 zebras x 90 days of 10-min fixes = 12.96 M fixes) runs in a fresh child
process so its peak resident memory is its own.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from tools.shared_data import DATASETS  # noqa: E402

SCALE_CHILD = """
import json, resource, sys, time
sys.path.insert(0, {root!r})
from uavmon.traces import load_raw, project
t0 = time.perf_counter()
raw = load_raw({spec!r})
t1 = time.perf_counter()
tracks = project(raw, 100_000.0, 100_000.0)
t2 = time.perf_counter()
print(json.dumps({{"fixes": raw.n_fixes, "generate_s": t1 - t0, "project_s": t2 - t1,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}}))
"""


def best_of(repeats: int, work) -> float:
    """The fastest of `repeats` runs, in seconds (the least disturbed by other load)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        work()
        times.append(time.perf_counter() - t0)
    return min(times)


def scale_run(spec: str) -> dict:
    child = subprocess.run([sys.executable, "-c", SCALE_CHILD.format(root=str(REPO_ROOT), spec=spec)],
                           capture_output=True, text=True, check=True)
    return json.loads(child.stdout)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="skip the 13 M-fix scale run")
    args = parser.parse_args()
    from uavmon.traces import load_raw, load_tracks, read_movebank

    for name in ("buffalo", "coati"):
        path = DATASETS / f"{name}.csv"
        fixes = read_movebank(path).n_fixes
        seconds = best_of(5, lambda p=path: read_movebank(p))
        print(f"read {name}.csv: {fixes:,} fixes in {seconds * 1000:.1f} ms "
              f"({fixes / seconds / 1e6:.2f} M fixes/s)")
    for name in ("zebra", "tortoise"):
        fixes = load_raw(name).n_fixes
        generate = best_of(3, lambda n=name: load_raw(n))
        both = best_of(3, lambda n=name: load_tracks(n, area_w_m=100_000.0, area_h_m=100_000.0))
        print(f"{name}: {fixes:,} fixes generated in {generate * 1000:.0f} ms, "
              f"generated + projected in {both * 1000:.0f} ms")
    if not args.quick:
        for spec in ("zebra:animals=1000,days=90", "tortoise:animals=1000,days=90"):
            r = scale_run(spec)
            print(f"scale {spec}: {r['fixes']:,} fixes generated in {r['generate_s']:.2f} s, projected in "
                  f"{r['project_s']:.2f} s, peak memory {r['peak_rss_mb']:.0f} MB")
    print(f"(this process peak memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
