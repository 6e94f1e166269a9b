"""Events from animal movement (paper section 5.1.2), as flat arrays sorted by time.

- An animal seen in a cell other than the one of its previous fix makes an event (its first
  fix in the network is one too: the animal has just appeared there).
- An animal that stays in its cell makes one event in every Δt window after it entered
  the cell: at its first fix in each window [entry + kΔt, entry + (k+1)Δt), k = 1, 2, ...
  (a periodic record, once every Δt, that needs no per-fix loop).
Fixes outside the network area (possible with --true-scale) make no event and reset the
animal's cell, so re-entering the area is a move.
Events happen at fix times: a sensor can only report what the track shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.tracks import Tracks


@dataclass
class EventTable:
    """All events of a scenario, sorted by time (ties by cell)."""

    t_s: np.ndarray  # float64 seconds on the simulation clock
    cell: np.ndarray  # int32
    animal: np.ndarray  # int32
    ir: np.ndarray  # float64 initial reward (the VoI's A)
    n_cells: int

    def __len__(self) -> int:
        return len(self.t_s)

    def per_cell(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """For each cell, its (times, irs) in time order: what that cluster head buffers."""
        order = np.argsort(self.cell, kind="stable")
        cells = self.cell[order]
        bounds = np.searchsorted(cells, np.arange(self.n_cells + 1))
        t, ir = self.t_s[order], self.ir[order]
        return [(t[bounds[c]:bounds[c + 1]], ir[bounds[c]:bounds[c + 1]]) for c in range(self.n_cells)]

    def counts_per_cell(self) -> np.ndarray:
        return np.bincount(self.cell, minlength=self.n_cells)


def events_from_tracks(tracks: Tracks, grid: Grid, dt_stay_s: float, ir: float) -> EventTable:
    """Turn fixes into events with the paper's two rules, vectorised over all fixes."""
    n = tracks.n_fixes
    if n == 0:
        return EventTable(np.zeros(0), np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32),
                          np.zeros(0), grid.n_cells)
    cells = grid.cells_of(tracks.x_m, tracks.y_m)
    t = tracks.t_s
    new_run = np.ones(n, dtype=bool)
    new_run[1:] = (tracks.animal[1:] != tracks.animal[:-1]) | (cells[1:] != cells[:-1])
    run_start = np.flatnonzero(new_run)
    run_id = np.cumsum(new_run) - 1
    window = np.floor((t - t[run_start][run_id]) / dt_stay_s).astype(np.int64)
    new_window = np.ones(n, dtype=bool)
    new_window[1:] = window[1:] != window[:-1]
    is_event = (cells >= 0) & (new_run | new_window)
    idx = np.flatnonzero(is_event)
    t_ev, c_ev, a_ev = t[idx], cells[idx].astype(np.int32), tracks.animal[idx]
    order = np.lexsort((c_ev, t_ev))
    return EventTable(t_ev[order], c_ev[order], a_ev[order],
                      np.full(len(order), float(ir)), grid.n_cells)
