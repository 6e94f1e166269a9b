"""Which events a planner leaves behind, and where: the events still in the heads when the
mission ends, per cell, with how long before the end the UAV was last there.

On every dataset x grid of the README's tables (as `tools/harvest_table.py` builds them), one
run of the planner; a missed event is one that happened after its cell's last visit. Beside
it, the events no flight at all could collect (`uavmon.sim.collectable.unavoidable_misses`: a
lower bound on anyone's misses), so the share collected is read against what is possible.

    python tools/missed_events.py                          # harvest, all twelve
    python tools/missed_events.py --planner freshness --datasets zebra --grids 8
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

HOUR_S = 3600.0


def missed_by_cell(scenario, planner: str) -> tuple[int, int, int, dict[int, tuple[int, float]]]:
    """(events up to the horizon, missed, missed in the last 2 h, {cell: (missed, hours since
    its last visit at the end)}) of run 0 of `planner`."""
    import numpy as np

    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_seed
    from uavmon.sim.engine import fly

    log = fly(scenario, make_planner(planner, scenario.params), run_seed(0, 0))
    last = np.full(scenario.grid.n_cells, -np.inf)
    for visit in log.visits:
        if visit.arrival_s <= scenario.horizon_s:
            last[visit.cell] = visit.arrival_s
    ev = scenario.events
    happened = ev.t_s <= scenario.horizon_s
    missed = happened & (ev.t_s > last[ev.cell])
    late = missed & (ev.t_s > scenario.horizon_s - 2 * HOUR_S)
    cells, counts = np.unique(ev.cell[missed], return_counts=True)
    per_cell = {int(c): (int(k), float(scenario.horizon_s - last[c]) / HOUR_S)
                for c, k in zip(cells, counts, strict=True)}
    return int(happened.sum()), int(missed.sum()), int(late.sum()), per_cell


def main(argv: list[str]) -> int:
    from tools.harvest_table import add_cell_arguments, chosen_cells, most_collectable, scenario_of
    from uavmon.sim.collectable import unavoidable_misses

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_cell_arguments(ap, "harvest")
    planner, chosen = chosen_cells(ap, ap.parse_args(argv))
    print(f"events {planner} leaves in the heads at the end: cell: missed (hours since its last visit)")
    for name, n in chosen:
        scenario = scenario_of(name, n)
        total, missed, late, per_cell = missed_by_cell(scenario, planner)
        floor = unavoidable_misses(scenario)
        cells = ", ".join(f"{c}: {k} ({'never' if h == float('inf') else f'{h:.1f} h'})"
                          for c, (k, h) in per_cell.items())
        print(f"{name:9s} {n}x{n}: collected {100 * (1 - missed / max(total, 1)):5.1f} %, missed "
              f"{missed}/{total} (no flight misses fewer than {floor}: any flight collects "
              f"{most_collectable(floor, total)}), {late} in the last 2 h; {cells}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
