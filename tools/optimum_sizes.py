"""Where the exact optimum is within reach: solve it on instances of growing size, replay each
optimal flight through the simulator, and print the sizes, state counts and solve times
(docs/planning.md, "Where the optimum is exact").

    python tools/optimum_sizes.py                       # the default list below
    python tools/optimum_sizes.py buffalo:4:48 zebra:8:12
    python tools/optimum_sizes.py --bounds-only          # both relaxations, no optimum
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from tools.planning_table import options  # noqa: E402
from uavmon.sim.optimum import TooLarge  # noqa: E402
from uavmon.sim.references import optimum_once, voi_bound  # noqa: E402
from uavmon.sim.relaxation import relaxation_bound  # noqa: E402
from uavmon.sim.scenario import prepare_scenario  # noqa: E402
from uavmon.sim.scenario_options import scenario_from_tracks  # noqa: E402

DEFAULT = ("buffalo:3:6", "buffalo:3:24", "buffalo:4:6", "buffalo:4:12", "buffalo:4:24", "buffalo:4:72",
           "buffalo:5:24", "buffalo:8:24", "coati:4:24", "zebra:4:24", "tortoise:4:24", "buffalo:4:168")


def main(argv: list[str]) -> int:
    bounds_only = "--bounds-only" in argv
    argv = [a for a in argv if a != "--bounds-only"]
    if bounds_only:
        print("| instance | events | window relaxation | per-round relaxation | A × events |")
        print("|---|---:|---:|---:|---:|")
    else:
        print("| instance | events | event groups | states | solve s | optimum | relaxation | A × events |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for spec in argv or DEFAULT:
        name, grid, hours = spec.split(":")
        opts = options(name, int(grid))
        full = scenario_from_tracks(opts, opts.tracks_source().load())
        world = prepare_scenario(full.tracks, full.params, float(hours), label=name)
        label = f"{name} {grid}×{grid} {hours} h"
        events = int((world.events.t_s <= world.horizon_s).sum())
        if bounds_only:
            windows = relaxation_bound(world, per_round_max=0).voi
            lower = relaxation_bound(world, per_round_max=10**9)  # the lower of both
            per_round = f"{lower.voi:.1f}" if lower.method == "rounds" else "not lower"
            print(f"| {label} | {events} | {windows:.1f} | {per_round} | {voi_bound(world):.0f} |",
                  flush=True)
            continue
        t0 = time.perf_counter()
        try:
            metrics, solved = optimum_once(world)
        except TooLarge as exc:
            print(f"| {label} | {events} | – | – | – | refused: {exc} | – | – |", flush=True)
            continue
        seconds = time.perf_counter() - t0
        bound = relaxation_bound(world, lower=metrics.voi_total).voi
        print(f"| {label} | {events} | {solved['groups']} | {solved['states']} | {seconds:.1f} | "
              f"{metrics.voi_total:.1f} | {bound:.1f} | {voi_bound(world):.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
