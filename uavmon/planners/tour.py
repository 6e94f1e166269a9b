"""The shortest closed tour of all cell centres, starting and ending at the start cell.

On a full rectangular grid of square cells the optimum is known and built directly:
- n·m even (both sides ≥ 2): a serpentine Hamiltonian cycle of unit steps,
  length n·m·side (no closed tour of n·m points a side apart can be shorter);
- n·m odd: no unit-step cycle exists (the grid graph is bipartite with unequal colour
  classes), and one diagonal step is enough: (n·m − 1 + √2)·side;
- a single row or column: out and back, 2·(k − 1)·side (the inner cells twice per cycle);
- one cell: the tour is that cell (the UAV hovers).
Cells that are not square get the best of the serpentine constructions in both
orientations and (up to TWO_OPT_MAX_CELLS cells) a nearest-neighbour tour improved by 2-opt.
"""

from __future__ import annotations

import math

import numpy as np

from uavmon.model.grid import Grid

Rc = tuple[int, int]
TWO_OPT_MAX_CELLS = 400  # 2-opt is quadratic per pass; bigger grids keep the serpentines


def closed_tour(grid: Grid, start: int = 0) -> list[int]:
    """Cell indices of a shortest closed tour beginning at `start` (not repeated at the end)."""
    rows, cols = grid.rows, grid.cols
    if grid.n_cells == 1:
        return [0]
    if rows == 1 or cols == 1:
        line = list(range(grid.n_cells))
        return _rotate(line + line[-2:0:-1], start)
    candidates = [_cells(grid, rc) for rc in _constructions(rows, cols)]
    if not math.isclose(grid.cell_w, grid.cell_h, rel_tol=1e-12) and grid.n_cells <= TWO_OPT_MAX_CELLS:
        candidates.append(_two_opt(grid.distances, _nearest_neighbour(grid.distances, start)))
    best = min(candidates, key=lambda tour: tour_length(grid, tour))
    return _rotate(best, start)


def tour_length(grid: Grid, tour: list[int]) -> float:
    """Length in metres of the closed tour (including the leg back to its first cell)."""
    d = grid.distances
    return float(sum(d[a, b] for a, b in zip(tour, tour[1:] + tour[:1], strict=True)))


def _constructions(rows: int, cols: int) -> list[list[Rc]]:
    """Exact unit-step (or one-diagonal) cycles from (0, 0), in each orientation that exists."""
    if rows % 2 and cols % 2:
        return [_odd_cycle(rows, cols)]
    tours = []
    if rows % 2 == 0:
        tours.append(_serpentine(rows, cols))
    if cols % 2 == 0:
        tours.append([(c, r) for r, c in _serpentine(cols, rows)])
    return tours


def _serpentine(rows: int, cols: int) -> list[Rc]:
    """Even `rows`: row 0 eastwards, rows 1.. snake over columns 1.., back up column 0."""
    path = [(0, c) for c in range(cols)]
    for r in range(1, rows):
        span = range(cols - 1, 0, -1) if r % 2 else range(1, cols)
        path.extend((r, c) for c in span)
    path.extend((r, 0) for r in range(rows - 1, 0, -1))
    return path


def _odd_cycle(rows: int, cols: int) -> list[Rc]:
    """Odd rows and cols (≥ 3): snake to the last two rows, zigzag them by columns, one
    diagonal into column 0, back up column 0."""
    path = [(0, c) for c in range(cols)]
    for r in range(1, rows - 2):
        span = range(cols - 1, 0, -1) if r % 2 else range(1, cols)
        path.extend((r, c) for c in span)
    top, bottom = rows - 2, rows - 1
    for c in range(cols - 1, 0, -1):
        path.extend([(top, c), (bottom, c)] if (cols - 1 - c) % 2 == 0 else [(bottom, c), (top, c)])
    path.extend([(bottom, 0), (top, 0)])  # the one diagonal: (top, 1) -> (bottom, 0)
    path.extend((r, 0) for r in range(rows - 3, 0, -1))
    return path


def _cells(grid: Grid, path: list[Rc]) -> list[int]:
    return [r * grid.cols + c for r, c in path]


def _rotate(tour: list[int], start: int) -> list[int]:
    i = tour.index(start)
    return tour[i:] + tour[:i]


def _nearest_neighbour(d: np.ndarray, start: int) -> list[int]:
    n = len(d)
    unvisited = np.ones(n, dtype=bool)
    tour = [start]
    unvisited[start] = False
    for _ in range(n - 1):
        row = np.where(unvisited, d[tour[-1]], np.inf)
        nxt = int(np.argmin(row))
        tour.append(nxt)
        unvisited[nxt] = False
    return tour


def _two_opt(d: np.ndarray, tour: list[int]) -> list[int]:
    """Reverse segments while any reversal shortens the closed tour (first improvement)."""
    t = np.array(tour)
    n = len(t)
    improved = True
    while improved:
        improved = False
        for i in range(n - 2):
            a, b = t[i], t[i + 1]
            c = t[i + 2:]
            e = np.roll(t, -1)[i + 2:]
            gain = d[a, b] + d[c, e] - d[a, c] - d[b, e]
            if i == 0:
                gain = gain[:-1]  # (t[n-1], t[0]) is the edge (a, b)'s neighbour, not a swap
            j = int(np.argmax(gain)) if len(gain) else 0
            if len(gain) and gain[j] > 1e-9:
                k = i + 2 + j
                t[i + 1:k + 1] = t[i + 1:k + 1][::-1]
                improved = True
    return t.tolist()
