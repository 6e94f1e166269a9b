"""What all runs and planners of one scenario share, computed once.

A scenario is the tracks, the model parameters and the horizon. From them come the grid,
the events (one table, shared read-only by every run), and the leg durations. A scenario
pickles without its derived caches, so a sweep can ship it to other processes cheaply.

Time: t = 0 is the simulation start; the horizon is `hours` after it. A leg of d metres
takes ceil(d / (speed · round)) whole rounds, at least one (a stay hovers for one round):
the UAV flies d / speed seconds, then hovers at the target until that round ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from uavmon.errors import BadInput
from uavmon.model.events import EventTable, events_from_tracks
from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.tracks import Tracks
from uavmon.model.travel import leg_rounds
from uavmon.sim.clock import round_samples, whole_rounds
from uavmon.sim.encounters import EncounterIndex

EVENT_CHUNK_FIXES = 1 << 20  # fixes per group of animals when making events

_CACHES = ("leg_rounds", "leg_flight_s", "cell_buffers", "encounter_index")


@dataclass
class Scenario:
    """The world of one experiment; read-only once built (see `prepare_scenario`)."""

    params: ModelParams
    grid: Grid
    tracks: Tracks
    events: EventTable
    horizon_s: float
    label: str = ""

    @property
    def n_rounds(self) -> int:
        """Whole rounds within the horizon; the encounter check runs at the end of each."""
        return whole_rounds(self.horizon_s, self.params.round_s)

    @cached_property
    def leg_rounds(self) -> list[list[int]]:
        """Rounds to fly from cell i to cell j (`model.travel`), as nested lists for the hot loop."""
        return leg_rounds(self.grid, self.params).tolist()

    @cached_property
    def leg_flight_s(self) -> list[list[float]]:
        """Seconds in the air from cell i to j at the fixed speed (never past the leg's rounds)."""
        seconds = self.grid.distances / self.params.speed_mps
        whole = np.array(self.leg_rounds, dtype=np.float64) * self.params.round_s
        return np.minimum(seconds, whole).tolist()

    @cached_property
    def cell_buffers(self) -> list[tuple[list[float], np.ndarray, np.ndarray]]:
        """Per cell: event times as a list (for bisect) and as an array, and the IRs. The arrays
        are read-only: visits hand out views of them, shared by every run."""
        buffers = []
        for t, ir in self.events.per_cell():
            t.flags.writeable = False
            ir.flags.writeable = False
            buffers.append((t.tolist(), t, ir))
        return buffers

    @cached_property
    def encounter_index(self) -> EncounterIndex:
        """Where the animals can be at each round's end, shared by every run's metrics."""
        return EncounterIndex(self.tracks, round_samples(self.horizon_s, self.params.round_s))

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k not in _CACHES}


def trim_tracks(tracks: Tracks, horizon_s: float) -> Tracks:
    """Fixes up to the horizon, plus each animal's first fix after it (so positions can
    still be interpolated up to the horizon). The same object when nothing is cut."""
    before = tracks.t_s <= horizon_s
    keep = before.copy()
    same_animal = tracks.animal[1:] == tracks.animal[:-1]
    keep[1:] |= before[:-1] & same_animal
    if keep.all():
        return tracks
    return Tracks(tracks.animal[keep], tracks.t_s[keep], tracks.x_m[keep], tracks.y_m[keep],
                  list(tracks.names), tracks.source, dict(tracks.skipped))


def scenario_events(tracks: Tracks, grid: Grid, params: ModelParams, horizon_s: float) -> EventTable:
    """The events up to the horizon, made a group of animals at a time: a big scenario's
    temporaries then stay at about EVENT_CHUNK_FIXES fixes (events never span animals)."""
    bounds = np.searchsorted(tracks.animal, np.arange(tracks.n_animals + 1))
    parts = []
    first = 0
    while first < tracks.n_animals:
        last = int(np.searchsorted(bounds, bounds[first] + EVENT_CHUNK_FIXES, side="right")) - 1
        last = min(max(last, first + 1), tracks.n_animals)
        sl = slice(int(bounds[first]), int(bounds[last]))
        group = Tracks(tracks.animal[sl], tracks.t_s[sl], tracks.x_m[sl], tracks.y_m[sl], tracks.names)
        ev = events_from_tracks(group, grid, params.dt_stay_s, params.initial_reward)
        keep = ev.t_s <= horizon_s
        parts.append((ev.t_s[keep], ev.cell[keep], ev.animal[keep], ev.ir[keep]))
        first = last
    if not parts:
        return events_from_tracks(tracks, grid, params.dt_stay_s, params.initial_reward)
    t, cell, animal, ir = (np.concatenate(c) for c in zip(*parts, strict=True))
    order = np.lexsort((cell, t))
    return EventTable(t[order], cell[order], animal[order], ir[order], grid.n_cells)


def prepare_scenario(tracks: Tracks, params: ModelParams, hours: float, label: str = "") -> Scenario:
    """Build the grid and the events of the first `hours` of `tracks`."""
    if not (math.isfinite(hours) and hours > 0):
        raise BadInput(f"--hours must be a positive number of hours, got {hours}")
    horizon_s = hours * 3600.0
    grid = Grid(params.rows, params.cols, params.area_w_m, params.area_h_m)
    trimmed = trim_tracks(tracks, horizon_s)
    events = scenario_events(trimmed, grid, params, horizon_s)
    return Scenario(params, grid, trimmed, events, horizon_s, label)
