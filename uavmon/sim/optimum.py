"""The offline optimum: the most VoI one UAV can collect knowing every event, found exactly.

A reference, never a planner: it reads the whole event table. It is a dynamic programme over
decision epochs, the simulator's own: at the end of round T the UAV hands over at cell c, then
flies to any cell j, arriving legs[c][j] rounds later (a stay is one round), where the head of j
hands over everything buffered since its last visit (`sim.collectable` gives each group of events
its worth at every round). The future of a flight depends on where it is, when, and which event
groups still wait in each head; since a handover empties its head, that is one number per cell
(how many of the cell's groups have been collected), so a state is (T, c, those counts).

Exact pruning only:
- equal states keep the larger VoI;
- state B at (T, c) is dropped when another, A, has V_A ≥ V_B + (VoI that waits in B's heads but
  not in A's, valued at T): any continuation from B collects at most that much more than the same
  continuation from A (what B still holds can only lose value from T on);
- a move i → j is left out when a stop at some k on the way takes no longer (legs[i][k] +
  legs[k][j] ≤ legs[i][j]): the stop collects at least as much.
The state count grows quickly with cells, hours and events, so `solve_optimum` refuses instances
of more than MAX_NODES cell-rounds at once, and stops past `max_states` (`TooLarge` both times)
instead of running for ever; `tools/planning_table.py` solves a window of the mission then.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from uavmon.model.grid import START_CELL, Grid
from uavmon.planners.base import Visit
from uavmon.sim.collectable import event_groups
from uavmon.sim.scenario import Scenario

DEFAULT_MAX_STATES = 400_000  # about 8×8 cells over 24 h: minutes of one core
MAX_NODES = 100_000  # cells × rounds: checked before solving, so a hopeless instance fails at once


class TooLarge(RuntimeError):
    """The instance has more states than the solver was allowed to keep."""


@dataclass
class OptimalFlight:
    """The solved optimum: its VoI and its handovers."""

    voi: float
    handovers: list[tuple[int, int]]  # (cell, round), from (START_CELL, 0), in flight order
    solve_s: float
    size: dict[str, int] = field(default_factory=dict)

    def targets(self) -> list[int]:
        """The decisions that fly it: the cell of each handover after the start."""
        return [cell for cell, _ in self.handovers[1:]]


def useful_moves(legs: np.ndarray) -> list[list[int]]:
    """Per cell, the targets worth a decision: itself (a stay) and the moves no stop makes free."""
    n = len(legs)
    moves = []
    for i in range(n):
        targets = [i]
        for j in range(n):
            if j == i:
                continue
            via = legs[i, :] + legs[:, j]
            via[[i, j]] = np.iinfo(np.int64).max
            if not (via <= legs[i, j]).any():
                targets.append(j)
        moves.append(targets)
    return moves


class _CellGroups:
    """One cell's event groups in time order, and what a handover collects from them."""

    def __init__(self, rounds: np.ndarray, worth: np.ndarray, decay: float) -> None:
        self.rounds = rounds.tolist()
        self.worth = worth.tolist()
        self.decay = decay
        self._r = rounds
        self._w = worth

    def upto(self, t: int) -> int:
        """Groups collectable by a handover at round t (their count from the first)."""
        return int(np.searchsorted(self._r, t, side="right"))

    def gain(self, first: int, last: int, t: int) -> float:
        """VoI of groups first..last−1 handed over at round t."""
        d, total = self.decay, 0.0
        for k in range(first, last):
            total += self.worth[k] * d ** (t - self.rounds[k])
        return total

    def waiting(self, counts: np.ndarray, t: int) -> np.ndarray:
        """VoI at round t of the groups not yet collected, for an array of collected counts."""
        n = self.upto(t)
        if n == 0:
            return np.zeros(len(counts))
        values = self._w[:n] * self.decay ** (t - self._r[:n])
        tail = np.concatenate((np.cumsum(values[::-1])[::-1], [0.0]))
        return tail[np.minimum(counts, n)]


def check_size(scenario: Scenario) -> None:
    """`TooLarge` at once when the instance has more than MAX_NODES cell-rounds."""
    n_cells, n_rounds = scenario.grid.n_cells, scenario.n_rounds
    if n_cells * (n_rounds + 1) > MAX_NODES:
        raise TooLarge(f"the optimum is solved up to {MAX_NODES} cell-rounds, this instance has "
                       f"{n_cells} cells × {n_rounds + 1} rounds")


def solve_optimum(scenario: Scenario, max_states: int = DEFAULT_MAX_STATES) -> OptimalFlight:
    """The optimal flight of `scenario` (see the module docstring); `TooLarge` past `max_states`."""
    t0 = time.perf_counter()
    check_size(scenario)
    n_cells, n_rounds = scenario.grid.n_cells, scenario.n_rounds
    legs = np.array(scenario.leg_rounds, dtype=np.int64)
    groups = event_groups(scenario)
    cells = [_CellGroups(groups.first_round[groups.cell == c], groups.worth[groups.cell == c], groups.decay)
             for c in range(n_cells)]
    moves = useful_moves(legs)
    leg = legs.tolist()
    # buckets[T]: {(cell, counts): (voi, parent)}; parent = (T', (cell', counts')) or None.
    buckets: list[dict] = [dict() for _ in range(n_rounds + 1)]
    start_counts = [0] * n_cells
    start_counts[START_CELL] = cells[START_CELL].upto(0)
    start_gain = cells[START_CELL].gain(0, start_counts[START_CELL], 0)
    buckets[0][(START_CELL, tuple(start_counts))] = (start_gain, None)
    best_voi, best_at = start_gain, (0, (START_CELL, tuple(start_counts)))
    kept = 0
    for t in range(n_rounds + 1):
        bucket = buckets[t]
        if not bucket:
            continue
        _drop_dominated(bucket, cells, t)
        kept += len(bucket)
        if kept > max_states:
            raise TooLarge(f"the optimum needs more than {max_states} states "
                           f"({n_cells} cells, {n_rounds} rounds, {len(groups)} event groups)")
        upto_cache: dict[tuple[int, int], int] = {}
        for key, (voi, _) in bucket.items():
            if voi > best_voi:
                best_voi, best_at = voi, (t, key)
            cell, counts = key
            for j in moves[cell]:
                arrive = t + leg[cell][j]
                if arrive > n_rounds:
                    continue
                n_j = upto_cache.get((j, arrive))
                if n_j is None:
                    n_j = upto_cache[(j, arrive)] = cells[j].upto(arrive)
                have = counts[j]
                if n_j > have:
                    gain = cells[j].gain(have, n_j, arrive)
                    new_counts = (*counts[:j], n_j, *counts[j + 1:])
                else:
                    gain, new_counts = 0.0, counts
                new_key = (j, new_counts)
                target = buckets[arrive]
                old = target.get(new_key)
                value = voi + gain
                if old is None or value > old[0]:
                    target[new_key] = (value, (t, key))
    handovers = _walk_back(buckets, best_at)
    size = {"cells": n_cells, "rounds": n_rounds, "groups": len(groups), "states": kept}
    return OptimalFlight(float(best_voi), handovers, time.perf_counter() - t0, size)


def _drop_dominated(bucket: dict, cells: list[_CellGroups], t: int) -> None:
    """Remove the states another state of the same (round, cell) is sure to do at least as well as."""
    by_cell: dict[int, list] = {}
    for key in bucket:
        by_cell.setdefault(key[0], []).append(key)
    for keys in by_cell.values():
        if len(keys) < 2:
            continue
        counts = np.array([k[1] for k in keys], dtype=np.int64)
        voi = np.array([bucket[k][0] for k in keys])
        waiting = np.stack([cells[c].waiting(counts[:, c], t) for c in range(counts.shape[1])], axis=1)
        order = np.argsort(-voi, kind="stable")
        alive = np.ones(len(keys), dtype=bool)
        for pos, a in enumerate(order):
            if not alive[a]:
                continue
            rest = order[pos + 1:]
            rest = rest[alive[rest]]
            if len(rest) == 0:
                break
            # B (in rest, voi_B ≤ voi_A) is dropped if voi_A − voi_B ≥ Σ max(0, waiting_B − waiting_A).
            extra = np.maximum(waiting[rest] - waiting[a], 0.0).sum(axis=1)
            alive[rest[voi[a] - voi[rest] >= extra - 1e-12]] = False
        for k, keep in zip(keys, alive, strict=True):
            if not keep:
                del bucket[k]


def _walk_back(buckets: list[dict], at: tuple[int, tuple]) -> list[tuple[int, int]]:
    path = []
    t, key = at
    while True:
        path.append((key[0], t))
        parent = buckets[t][key][1]
        if parent is None:
            break
        t, key = parent
    return path[::-1]


class ReplayPlanner:
    """Flies a given list of target cells, then hovers: how the optimum is checked in `engine.fly`.

    Not a planner anyone picks (not in the registry): it exists so the optimal flight can be
    replayed through the real simulator and its VoI measured there.
    """

    name = "optimum"

    def __init__(self, targets: list[int]) -> None:
        self.targets = list(targets)

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self._next = 0

    def decide(self, cell: int, now_s: float) -> int:
        if self._next >= len(self.targets):
            return cell
        target = self.targets[self._next]
        self._next += 1
        return target

    def learn(self, visit: Visit) -> None:
        pass
