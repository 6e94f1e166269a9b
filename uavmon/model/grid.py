"""The virtual grid: rows x cols cells over a W x H area, one cluster head per cell.

Frame: local ENU metres centred on the network origin (x east, y north); the area spans
x in [-W/2, W/2], y in [-H/2, H/2]. Row 0 is the northern edge, column 0 the western one,
so cell 0 is the top-left (north-west) cell where the UAV starts (the paper's D).
Cell index = row * cols + col.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from uavmon.errors import BadInput

# The paper's nine actions, in its order: N, E, S, W, NE, SE, SW, NW, stay.
ACTION_NAMES: tuple[str, ...] = ("N", "E", "S", "W", "NE", "SE", "SW", "NW", "stay")
ACTION_DELTAS: tuple[tuple[int, int], ...] = (
    (-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1), (0, 0),
)
STAY = 8
START_CELL = 0  # the UAV's start, the paper's D: the top-left (north-west) cell


@dataclass(frozen=True)
class Grid:
    """Geometry and adjacency of the virtual grid; immutable, cheap to share."""

    rows: int
    cols: int
    width_m: float
    height_m: float

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise BadInput(f"grid must have at least 1x1 cells, got {self.rows}x{self.cols}")
        if self.width_m <= 0 or self.height_m <= 0:
            raise BadInput(f"grid area must be positive, got {self.width_m} x {self.height_m} m")

    @classmethod
    def square(cls, n: int, side_m: float) -> Grid:
        return cls(n, n, side_m, side_m)

    @property
    def n_cells(self) -> int:
        return self.rows * self.cols

    @property
    def cell_w(self) -> float:
        return self.width_m / self.cols

    @property
    def cell_h(self) -> float:
        return self.height_m / self.rows

    # -- indices ------------------------------------------------------------------------
    def cell(self, row: int, col: int) -> int:
        if not (0 <= row < self.rows and 0 <= col < self.cols):
            raise IndexError(f"cell ({row}, {col}) outside a {self.rows}x{self.cols} grid")
        return row * self.cols + col

    def row_col(self, cell: int) -> tuple[int, int]:
        if not 0 <= cell < self.n_cells:
            raise IndexError(f"cell {cell} outside a grid of {self.n_cells} cells")
        return divmod(int(cell), self.cols)

    # -- geometry -----------------------------------------------------------------------
    @cached_property
    def centres(self) -> np.ndarray:
        """(n_cells, 2) array of ENU cell centres (x east, y north), in metres."""
        rows, cols = np.divmod(np.arange(self.n_cells), self.cols)
        x = -self.width_m / 2 + (cols + 0.5) * self.cell_w
        y = self.height_m / 2 - (rows + 0.5) * self.cell_h
        return np.column_stack([x, y])

    def centre(self, cell: int) -> tuple[float, float]:
        x, y = self.centres[cell]
        return float(x), float(y)

    def cells_of(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Cell index of each ENU point; -1 for points outside the area.

        Points exactly on the eastern or southern boundary belong to the edge cell, so the
        whole closed area is covered.
        """
        xa = np.asarray(x, dtype=float)
        ya = np.asarray(y, dtype=float)
        finite = np.isfinite(xa) & np.isfinite(ya)
        xs = np.where(finite, xa, 0.0)
        ys = np.where(finite, ya, 0.0)
        col = np.floor((xs + self.width_m / 2) / self.cell_w).astype(np.int64)
        row = np.floor((self.height_m / 2 - ys) / self.cell_h).astype(np.int64)
        on_east = np.isclose(xa, self.width_m / 2)
        on_south = np.isclose(ya, -self.height_m / 2)
        col = np.where(on_east, self.cols - 1, col)
        row = np.where(on_south, self.rows - 1, row)
        inside = (col >= 0) & (col < self.cols) & (row >= 0) & (row < self.rows)
        inside &= finite
        return np.where(inside, row * self.cols + col, -1)

    def contains(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """True where an ENU point lies inside the (closed) network area."""
        xa = np.asarray(x, dtype=float)
        ya = np.asarray(y, dtype=float)
        half_w, half_h = self.width_m / 2, self.height_m / 2
        tol = 1e-9 * max(self.width_m, self.height_m)
        return (np.abs(xa) <= half_w + tol) & (np.abs(ya) <= half_h + tol)

    @cached_property
    def distances(self) -> np.ndarray:
        """(n_cells, n_cells) centre-to-centre distances in metres."""
        c = self.centres
        return np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])

    # -- actions ------------------------------------------------------------------------
    @cached_property
    def action_table(self) -> tuple[tuple[tuple[int, int], ...], ...]:
        """For each cell, the valid (action index, target cell) pairs in the paper's order.

        Corner cells have 4 actions (3 moves + stay), edge cells 6, inner cells 9.
        """
        table = []
        for cell in range(self.n_cells):
            row, col = divmod(cell, self.cols)
            pairs = []
            for action, (dr, dc) in enumerate(ACTION_DELTAS):
                r, c = row + dr, col + dc
                if 0 <= r < self.rows and 0 <= c < self.cols:
                    pairs.append((action, r * self.cols + c))
            table.append(tuple(pairs))
        return tuple(table)

    def actions(self, cell: int) -> list[int]:
        """Valid action indices at `cell` (see ACTION_NAMES)."""
        return [a for a, _ in self.action_table[cell]]

    def target(self, cell: int, action: int) -> int:
        """The cell reached from `cell` by `action`; ValueError if it leaves the grid."""
        for a, t in self.action_table[cell]:
            if a == action:
                return t
        raise ValueError(f"action {ACTION_NAMES[action]} is not available at cell {cell}")

    def neighbours(self, cell: int) -> list[int]:
        """The up-to-8 adjacent cells (no stay)."""
        return [t for a, t in self.action_table[cell] if a != STAY]


def parse_grid(text: str) -> tuple[int, int]:
    """Parse a grid option: ``4`` (4x4) or ``4x6`` (rows x cols)."""
    raw = text.strip().lower()
    parts = raw.split("x") if "x" in raw else [raw, raw]
    try:
        rows, cols = (int(p) for p in parts)
    except ValueError:
        raise BadInput(f"--grid: expected N or ROWSxCOLS, got {text!r}") from None
    if rows < 1 or cols < 1 or rows > 1000 or cols > 1000:
        raise BadInput(f"--grid: rows and cols must be within 1..1000, got {text!r}")
    return rows, cols
