"""Where a planner's VoI falls short of the clairvoyant's: the stays it knew of, and those it
had still to find.

A stay is a run of one animal's sightings in one cell (`model.events`: one per Δt while it
stays; another cell's sighting in between ends it). Each sighting of a stay is, for a flight:
- **known** if the flight had already been handed an earlier sighting of the same stay when
  this one happened: a planner can tell when it comes (`rendezvous`'s predictions);
- **first** if it is the stay's first sighting (the animal has just arrived);
- **unfound** if it is a later sighting of a stay the flight had not yet found.

For each class, the VoI the planner collects from those sightings and what the clairvoyant
collects from the same ones (classes are the planner's: what it knew). The gap that is left
in "first" and "unfound" is what finding animals sooner would win; the gap in "known" is
what better timing would.

    python tools/discovery_loss.py                                   # rendezvous, all twelve
    python tools/discovery_loss.py --planner harvest --datasets buffalo --grids 4,8
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

CLASSES = ("known", "first", "unfound")


def collection_times(visits, horizon_s: float) -> dict[tuple[int, float], float]:
    """(cell, event time) -> when a visit handed it over (up to the horizon)."""
    out: dict[tuple[int, float], float] = {}
    for visit in visits:
        if visit.arrival_s <= horizon_s:
            for t in visit.event_times_s.tolist():
                out.setdefault((visit.cell, t), visit.arrival_s)
    return out


def sighting_classes(events, horizon_s: float, collected: dict[tuple[int, float], float]
                     ) -> list[tuple[int, str]]:
    """(event index, class) of every event up to the horizon, for the flight that `collected`."""
    import numpy as np

    order = np.lexsort((events.t_s, events.animal))
    out: list[tuple[int, str]] = []
    stay_cell, stay_animal, found_at = -1, -1, float("inf")
    for i in order.tolist():
        t, cell, animal = float(events.t_s[i]), int(events.cell[i]), int(events.animal[i])
        if t > horizon_s:
            continue
        if animal != stay_animal or cell != stay_cell:  # a new stay begins
            stay_animal, stay_cell, found_at = animal, cell, float("inf")
            kind = "first"
        else:
            kind = "known" if found_at <= t else "unfound"
        out.append((i, kind))
        found_at = min(found_at, collected.get((cell, t), float("inf")))
    return out


def voi_of(events, i: int, collected: dict[tuple[int, float], float], b_per_min: float) -> float:
    from uavmon.model.voi import voi

    key = (int(events.cell[i]), float(events.t_s[i]))
    if key not in collected:
        return 0.0
    return float(voi(float(events.ir[i]), (collected[key] - key[1]) / 60.0, b_per_min))


def losses(scenario, planner: str) -> dict[str, tuple[int, float, float]]:
    """{class: (sightings, the planner's VoI from them, the clairvoyant's)} for run 0."""
    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_seed
    from uavmon.sim.engine import fly
    from uavmon.sim.references import reference_planner

    horizon, b = scenario.horizon_s, scenario.params.voi_b_per_min
    flown = fly(scenario, make_planner(planner, scenario.params), run_seed(0, 0))
    mine = collection_times(flown.visits, horizon)
    best = collection_times(fly(scenario, reference_planner(scenario), run_seed(0, 0)).visits, horizon)
    out = {k: [0, 0.0, 0.0] for k in CLASSES}
    for i, kind in sighting_classes(scenario.events, horizon, mine):
        row = out[kind]
        row[0] += 1
        row[1] += voi_of(scenario.events, i, mine, b)
        row[2] += voi_of(scenario.events, i, best, b)
    return {k: (int(n), v, c) for k, (n, v, c) in out.items()}


def main(argv: list[str]) -> int:
    from tools.harvest_table import add_cell_arguments, chosen_cells, scenario_of

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_cell_arguments(ap, "rendezvous")
    planner, cells = chosen_cells(ap, ap.parse_args(argv))
    head = " | ".join(f"{k}: n, {planner} / clairvoyant VoI" for k in CLASSES)
    print(f"| dataset | grid | {head} | gap found late (first + unfound) |")
    print("|---|---|" + "---:|" * (len(CLASSES) + 1))
    for name, n in cells:
        found = losses(scenario_of(name, n), planner)
        gap = sum(found[k][2] - found[k][1] for k in CLASSES)
        late = sum(found[k][2] - found[k][1] for k in ("first", "unfound"))
        row = " | ".join(f"{found[k][0]}, {found[k][1]:.0f} / {found[k][2]:.0f}" for k in CLASSES)
        share = f"{late / gap:.0%} of the gap" if gap > 0 else "no gap"
        print(f"| {name} | {n}×{n} | {row} | {late:.0f} ({share}) |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
