"""The same model as `engine` + `metrics`, written as the plain per-round loop.

Every round: the events of that round go into their cell's buffer; the UAV moves one
round's flight towards its target (hovering once there); if the leg is complete, the
target's head hands over its buffer and the planner decides again; then every animal's
interpolated position is compared with the UAV's. Nothing is vectorised or precomputed.

It is deliberately naive: the tests check that the fast engine and the vectorised metrics
give exactly what this gives, and `tools/bench_sim.py` times it as the baseline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavmon.model.grid import START_CELL
from uavmon.model.travel import LEG_TOL_M
from uavmon.planners.base import Planner, Visit, tell_mission_end
from uavmon.sim.scenario import Scenario


@dataclass
class PerRoundResult:
    visits: list[Visit]
    voi_total: float
    events_collected: int
    delays_min: list[float]
    encounters: int
    encounter_episodes: int


class _Animal:
    """One track, walked forward round by round."""

    def __init__(self, t: list[float], x: list[float], y: list[float]) -> None:
        self.t, self.x, self.y = t, x, y
        self.j = 0  # index of the fix at or before the current time
        self.near = False

    def position(self, now: float) -> tuple[float, float] | None:
        t = self.t
        if not t or now < t[0] or now > t[-1]:
            return None
        while self.j + 1 < len(t) and t[self.j + 1] <= now:
            self.j += 1
        j = self.j
        if j + 1 == len(t) or t[j + 1] == t[j]:
            return self.x[j], self.y[j]
        f = (now - t[j]) / (t[j + 1] - t[j])
        return self.x[j] + f * (self.x[j + 1] - self.x[j]), self.y[j] + f * (self.y[j + 1] - self.y[j])


def fly_per_round(scenario: Scenario, planner: Planner, rng: np.random.Generator) -> PerRoundResult:
    params, grid = scenario.params, scenario.grid
    round_s, step = params.round_s, params.speed_mps * params.round_s
    radius, b = params.observe_radius_m, params.voi_b_per_min
    centres = grid.centres.tolist()
    ev = scenario.events
    ev_t, ev_cell, ev_ir = ev.t_s.tolist(), ev.cell.tolist(), ev.ir.tolist()
    tr = scenario.tracks
    animals = [_Animal(tr.t_s[sl].tolist(), tr.x_m[sl].tolist(), tr.y_m[sl].tolist())
               for sl in tr.animal_slices()]
    buffers: list[list[tuple[float, float]]] = [[] for _ in range(grid.n_cells)]
    result = PerRoundResult([], 0.0, 0, [], 0, 0)
    next_event = 0

    def buffer_until(now: float) -> None:
        nonlocal next_event
        while next_event < len(ev_t) and ev_t[next_event] <= now:
            buffers[ev_cell[next_event]].append((ev_t[next_event], ev_ir[next_event]))
            next_event += 1

    def handover(cell: int, now: float) -> None:
        got = buffers[cell]
        buffers[cell] = []
        for t_event, ir in got:
            delay = (now - t_event) / 60.0
            result.voi_total += ir * math.exp(-b * delay)
            result.delays_min.append(delay)
        result.events_collected += len(got)
        times = np.array([g[0] for g in got], dtype=float)
        visit = Visit(cell, now, times, np.array([g[1] for g in got], dtype=float))
        result.visits.append(visit)
        planner.learn(visit)

    planner.reset(grid, START_CELL, rng)
    tell_mission_end(planner, scenario.horizon_s)
    buffer_until(0.0)
    handover(START_CELL, 0.0)
    x, y = centres[START_CELL]
    cell = START_CELL
    target = planner.decide(cell, 0.0)
    sx, sy, leg_rounds = x, y, 0
    for k in range(1, scenario.n_rounds + 1):
        now = k * round_s
        buffer_until(now)
        tx, ty = centres[target]
        length = math.hypot(tx - sx, ty - sy)
        leg_rounds += 1
        flown = leg_rounds * step
        if flown >= length - LEG_TOL_M:
            x, y = tx, ty
        else:
            x, y = sx + flown / length * (tx - sx), sy + flown / length * (ty - sy)
        if flown >= length - LEG_TOL_M:
            cell = target
            handover(cell, now)
            target = planner.decide(cell, now)
            sx, sy, leg_rounds = x, y, 0
        for animal in animals:
            pos = animal.position(now)
            near = pos is not None and math.hypot(pos[0] - x, pos[1] - y) <= radius
            if near:
                result.encounters += 1
                result.encounter_episodes += not animal.near
            animal.near = near
    return result
