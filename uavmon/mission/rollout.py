"""The cells a planner would fly, as a fixed sequence a mission file can hold.

A repeating tour (TSP) is flown `cycles` times. A planner that learns from visits (MDP,
greedy) is first trained offline by the simulator over a dataset's events, then rolled out
greedily (ε = 0) without further learning: the exported mission is what its learned table
says, not a replay of the training flight. Any other planner is asked `steps` times.
The sequence starts at the start cell, where the UAV takes off and its first cluster head
is read, as in the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

from uavmon.errors import BadInput
from uavmon.model.grid import START_CELL, Grid
from uavmon.model.params import ModelParams

# Planners whose decisions come from what visits taught them: exporting one untrained
# would export its tie-breaking coin flips.
LEARNING_PLANNERS = frozenset({"mdp", "greedy"})


@dataclass(frozen=True)
class Rollout:
    cells: list[int]
    description: str


def planner_cells(name: str, params: ModelParams, grid: Grid, *, steps: int | None = None,
                  cycles: int | None = None, seed: int = 0, scenario: object | None = None) -> Rollout:
    """The cell sequence of planner `name` (trained on `scenario` when it learns)."""
    from uavmon.planners import make_planner
    from uavmon.sim import fly, run_seed

    planner = make_planner(name, params)
    rng = run_seed(seed, 0)
    if name in LEARNING_PLANNERS and scenario is None:
        raise BadInput(f"--planner {name}: it learns from visits, so it must be trained before export; "
                       "give --train DATASET (e.g. --train zebra)")
    if scenario is not None and name not in LEARNING_PLANNERS:
        raise BadInput(f"--train: planner {name} learns nothing from visits; drop --train")
    now = 0.0
    if scenario is not None:
        if scenario.grid != grid:
            raise BadInput("--train: the training scenario's grid differs from the exported one")
        fly(scenario, planner, rng)
        now = scenario.horizon_s
        trained = f"trained on {scenario.label or 'the dataset'} ({scenario.horizon_s / 3600:g} h), "
    else:
        planner.reset(grid, START_CELL, rng)
        trained = ""
    if hasattr(planner, "epsilon"):
        planner.epsilon = 0.0  # the greedy rollout of what it learned
    tour = getattr(planner, "tour", None)
    if tour is not None:
        if steps is not None:
            raise BadInput(f"--steps: {name} flies whole tours; use --cycles N")
        count = (cycles or 1) * len(tour)
        what = f"{cycles or 1} cycle(s) of a {len(tour)}-cell tour"
    else:
        if cycles is not None:
            raise BadInput(f"--cycles: {name} does not fly a repeating tour; use --steps N")
        count = steps if steps is not None else grid.n_cells
        what = f"{'greedy (ε = 0) rollout' if trained else 'rollout'} of {count} decisions"
    cells = [START_CELL]
    for _ in range(count):
        target = planner.decide(cells[-1], now)
        if int(target) != target or not 0 <= int(target) < grid.n_cells:
            raise ValueError(f"planner {name} returned {target!r}, not a cell of the grid")
        now += grid.distances[cells[-1], int(target)] / params.speed_mps
        cells.append(int(target))
    return Rollout(cells, f"{name}: {trained}{what}")
