"""Benchmark of `uavmon sweep`: the paper's full sweep on 1 and 2 local workers, and the scaling.

The sweep: ε in 0, 0.2, …, 1 × grid 2×2 … 8×8 × 10 runs of MDP on zebra, tortoise and
buffalo.csv (aligned starts, 700 h) = 1,260 runs. Timed, each in a fresh directory:
1. `serial`: the same 1,260 runs in this process, one after another (scenarios built once):
   the compute a sweep has to distribute, without any executor.
2. `uavmon sweep --workers 1` and `--workers 2`, as a user runs it (a new process: start-up,
   worker spawn, dataset loading, journal, tables and per-cell JSON included).
Best of `--repeats` (by wall time; its CPU time of all the sweep's processes is shown
beside it); the two sweeps' tables are checked to be byte-identical. The scaling ratio is
wall(1 worker) / wall(2 workers). The load average is printed: on a shared machine other
work takes cores from the workers, which the CPU times make visible.

    python tools/bench_sweep.py                 # 3 repeats
    python tools/bench_sweep.py --repeats 1 --json OUT.json
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tools.shared_data import DATASETS  # noqa: E402

PARAMS = ["--param", "epsilon=0:1:0.2", "--param", "grid=2..8"]
RUNS = 10


def datasets() -> list[str]:
    return ["zebra", "tortoise", f"{DATASETS / 'buffalo.csv'}@hours=700,align-starts"]


def sweep_args() -> list[str]:
    args = []
    for d in datasets():
        args += ["--dataset", d]
    return [*args, *PARAMS, "--runs", str(RUNS), "--no-progress"]


def serial_seconds() -> tuple[float, int]:
    """The sweep's runs in this process: build each scenario once, run its seeds."""
    import argparse as ap

    from uavmon.cli.sweep import add_parser
    from uavmon.sim.batch import run_once
    from uavmon.sweep.spec import build_spec
    from uavmon.sweep.worker import cached_scenario

    parser = ap.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["sweep", *sweep_args(), "--out", "unused"])
    spec = build_spec(args, args.scenario_defaults, ["mdp"], RUNS)
    start = time.perf_counter()
    n = 0
    for cell in spec.cells:
        scenario, _ = cached_scenario(cell.options)
        for k in range(RUNS):
            run_once(scenario, "mdp", cell.options.seed, k)
            n += 1
    return time.perf_counter() - start, n


def cli_seconds(workers: int, out: Path) -> tuple[float, float]:
    """Wall time of one `uavmon sweep`, and the CPU time of its whole process tree."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))
    before = _children_cpu()
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "uavmon", "sweep", *sweep_args(), "--workers", str(workers),
                           "--out", str(out)], cwd=REPO_ROOT, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"uavmon sweep --workers {workers} failed ({proc.returncode}): "
                         f"{proc.stderr.strip()}")
    return seconds, _children_cpu() - before


def _children_cpu() -> float:
    """CPU seconds of reaped children and theirs (the sweep joins its workers)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", metavar="OUT.json")
    args = parser.parse_args()
    if not (DATASETS / "buffalo.csv").is_file():
        raise SystemExit(f"buffalo.csv not found in {DATASETS}")

    serial = min(serial_seconds()[0] for _ in range(args.repeats))
    walls: dict[int, float] = {}
    cpus: dict[int, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        for workers in (1, 2):
            times = []
            for r in range(args.repeats):
                out = Path(tmp) / f"w{workers}-{r}"
                times.append(cli_seconds(workers, out))
                if r:
                    shutil.rmtree(out)
            walls[workers], cpus[workers] = min(times)
        for name in ("runs.csv", "voi_curve.csv"):
            a, b = (Path(tmp) / f"w{w}-0" / name for w in (1, 2))
            if a.read_bytes() != b.read_bytes():
                raise SystemExit(f"{name} differs between 1 and 2 workers")
        runs = len((Path(tmp) / "w1-0" / "runs.csv").read_text().splitlines()) - 1

    ratio = walls[1] / walls[2]
    figures = {
        "runs": runs, "repeats": args.repeats, "cores": len(os.sched_getaffinity(0)),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "serial_in_process_s": round(serial, 2), "workers_1_s": round(walls[1], 2),
        "workers_2_s": round(walls[2], 2), "scaling_1_to_2": round(ratio, 2),
        "workers_1_cpu_s": round(cpus[1], 2), "workers_2_cpu_s": round(cpus[2], 2),
    }
    print(f"full sweep: {runs} runs (ε 6 values x grid 2..8 x {RUNS} runs x 3 datasets, MDP), best of "
          f"{args.repeats}, {figures['cores']} cores, load average {figures['load_average_1min']}")
    print(f"  serial, in process (compute only)   {serial:7.2f} s")
    for workers in (1, 2):
        print(f"  uavmon sweep --workers {workers}            {walls[workers]:7.2f} s   "
              f"({cpus[workers]:.2f} s CPU in all its processes)")
    print(f"  scaling 1 -> 2 workers              {ratio:7.2f} x   (tables identical)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
