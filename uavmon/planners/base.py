"""The planner seam: one small interface for the simulator, `uavmon-fly` and user planners.

A planner sees the world only through `Visit`s, what a cluster head handed over when the
UAV reached it. It never reads the trace, so whatever it does in simulation it can do in
flight.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from uavmon.model.energy import FlightEnergy
from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams


class Visit(NamedTuple):
    """What one visit to a cell handed over: nothing else reaches a planner.

    A named tuple, not a dataclass: immutable all the same, and a 700-h run makes forty
    thousand of them, one per hovered round (a tuple is built five times faster)."""

    cell: int
    arrival_s: float
    event_times_s: np.ndarray  # when each collected event happened (read-only view)
    event_irs: np.ndarray  # each collected event's initial reward

    @property
    def n_events(self) -> int:
        return len(self.event_times_s)

    @property
    def ir_sum(self) -> float:
        return float(self.event_irs.sum()) if len(self.event_irs) else 0.0


@runtime_checkable
class Planner(Protocol):
    """Decide where to fly next; learn from what each visit collected."""

    name: str

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        """Forget everything; the UAV is at `start` at time 0."""

    def decide(self, cell: int, now_s: float) -> int:
        """The next cell to fly to from `cell` (the same cell means hover one round)."""

    def learn(self, visit: Visit) -> None:
        """Take in what the visit to the cell last decided handed over."""


@runtime_checkable
class PlansForMissionEnd(Protocol):
    """Optional: a planner that wants to know when the mission ends (to sweep the buffers
    before it). The end is part of the flight plan the operator gives, not of the world:
    every flight loop calls `tell_mission_end` right after `reset`."""

    def set_mission_end(self, end_s: float) -> None:
        """The mission ends at `end_s` on the clock `decide` and `Visit`s use."""


def tell_mission_end(planner: Planner, end_s: float) -> None:
    """Give the mission end to a planner that asks for it (`PlansForMissionEnd`); others ignore it."""
    if isinstance(planner, PlansForMissionEnd):
        planner.set_mission_end(float(end_s))


def reward_of(visit: Visit, params: ModelParams) -> float:
    """The paper's reward R (eq. 11): the IR sum of collected events, or R_negative."""
    return visit.ir_sum if visit.n_events else params.r_negative


@runtime_checkable
class HoversAhead(Protocol):
    """Optional: a planner that, having decided to hover, already knows it will hover the
    next rounds too, whatever they hand over. The simulator then flies those rounds in one
    step: it does not ask `decide` for them, and calls `learn` only with the ones that
    brought events and with the last (an empty visit tells nothing but its time, which the
    next visit of the same cell supersedes). The flight is the same, visit for visit."""

    def take_hover(self) -> int:
        """Rounds after the hover just decided that the planner hovers regardless; it will not
        be asked to decide them (0: none)."""


LAND = -1  # what `PlansOwnReturns.decide_on_battery` returns to fly home and land now


@runtime_checkable
class PlansOwnReturns(Protocol):
    """Optional: a planner that plans around the battery itself (to collect on the way home
    and to go back where the value is after a swap). Others are flown behind the simulator's
    safety layer, which sends them home when their next leg would eat into the reserve.

    The flight loop calls `set_vehicle` right after `reset` with the rules of the battery
    (`model.energy.FlightEnergy`), then `decide_on_battery` instead of `decide`; such a planner
    also `learn`s the handovers at home when landing and taking off, which nobody decided."""

    def set_vehicle(self, energy: FlightEnergy) -> None:
        """The battery's rules, home included."""

    def decide_on_battery(self, cell: int, now_s: float, left_wh: float, heading: float | None) -> int:
        """The next cell, or `LAND`; `left_wh` is what the battery holds, `heading` the
        aircraft's (None on the ground or hovering from take-off)."""
