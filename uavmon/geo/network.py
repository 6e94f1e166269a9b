"""The network on the globe: a `Grid` placed at a WGS84 origin through a `LocalFrame`.

The grid lives in local ENU metres centred on the network origin; missions, fences and GIS
files need the same geometry in latitude and longitude. This module is the one bridge, so a
cell centre, the area polygon and the "is this waypoint inside the network" check all use
one conversion and agree with each other to the millimetre.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from uavmon.geo.frame import LocalFrame
from uavmon.model.grid import START_CELL, Grid

# Most vertices one edge of the area polygon gets. A geofence is drawn with straight lines
# in latitude/longitude while the area is straight in ENU; putting vertices at the grid's
# cell boundaries keeps the two within centimetres, and capping them keeps the fence within
# what autopilots store (ArduPilot keeps a few dozen to a few hundred fence points).
MAX_VERTICES_PER_EDGE = 16


@dataclass(frozen=True)
class NetworkArea:
    """A grid of `rows x cols` cells whose centre sits at the frame's origin."""

    grid: Grid
    frame: LocalFrame

    @classmethod
    def at(cls, grid: Grid, lat0: float, lon0: float) -> NetworkArea:
        return cls(grid, LocalFrame(lat0, lon0))

    # -- points -------------------------------------------------------------------------
    @cached_property
    def centres_latlon(self) -> np.ndarray:
        """(n_cells, 2) array of cell-centre (lat, lon) in degrees."""
        c = self.grid.centres
        lat, lon = self.frame.to_latlon(c[:, 0], c[:, 1])
        return np.column_stack([lat, lon])

    def centre_latlon(self, cell: int) -> tuple[float, float]:
        lat, lon = self.centres_latlon[cell]
        return float(lat), float(lon)

    def centres_lla(self, alt_m: float) -> np.ndarray:
        """(n_cells, 3) array of cell-centre (lat, lon, alt): alt as given (e.g. above home)."""
        return np.column_stack([self.centres_latlon, np.full(self.grid.n_cells, float(alt_m))])

    def home_latlon(self, start: int = START_CELL) -> tuple[float, float]:
        """Where the UAV launches and returns by default: the start cell's centre."""
        return self.centre_latlon(start)

    def to_en(self, lat: ArrayLike, lon: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        return self.frame.to_en(lat, lon)

    def contains_latlon(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """True where a WGS84 point lies inside the (closed) network area."""
        e, n = self.frame.to_en(lat, lon)
        return self.grid.contains(e, n)

    def cells_of_latlon(self, lat: ArrayLike, lon: ArrayLike) -> np.ndarray:
        """Cell index of each WGS84 point; -1 outside the area."""
        e, n = self.frame.to_en(lat, lon)
        return self.grid.cells_of(e, n)

    # -- polygons -----------------------------------------------------------------------
    def _ring_en(self, x0: float, y0: float, x1: float, y1: float, n_x: int, n_y: int) -> np.ndarray:
        """Counter-clockwise ring (not closed) of a rectangle, `n_x`/`n_y` segments per edge."""
        xs = np.linspace(x0, x1, n_x + 1)
        ys = np.linspace(y0, y1, n_y + 1)
        south = np.column_stack([xs[:-1], np.full(n_x, y0)])
        east = np.column_stack([np.full(n_y, x1), ys[:-1]])
        north = np.column_stack([xs[::-1][:-1], np.full(n_x, y1)])
        west = np.column_stack([np.full(n_y, x0), ys[::-1][:-1]])
        return np.vstack([south, east, north, west])

    def _to_latlon_ring(self, ring_en: np.ndarray) -> list[tuple[float, float]]:
        lat, lon = self.frame.to_latlon(ring_en[:, 0], ring_en[:, 1])
        return [(float(a), float(b)) for a, b in zip(lat, lon, strict=True)]

    @cached_property
    def boundary_latlon(self) -> list[tuple[float, float]]:
        """The area's outline as a counter-clockwise (lat, lon) ring, first vertex not repeated.

        Vertices sit on the cell boundaries (at most MAX_VERTICES_PER_EDGE per edge), starting
        at the south-west corner.
        """
        g = self.grid
        ring = self._ring_en(-g.width_m / 2, -g.height_m / 2, g.width_m / 2, g.height_m / 2,
                             min(g.cols, MAX_VERTICES_PER_EDGE), min(g.rows, MAX_VERTICES_PER_EDGE))
        return self._to_latlon_ring(ring)

    def cell_polygon_latlon(self, cell: int) -> list[tuple[float, float]]:
        """One cell's outline as a counter-clockwise (lat, lon) ring of its 4 corners."""
        row, col = self.grid.row_col(cell)
        g = self.grid
        x0 = -g.width_m / 2 + col * g.cell_w
        y1 = g.height_m / 2 - row * g.cell_h
        return self._to_latlon_ring(self._ring_en(x0, y1 - g.cell_h, x0 + g.cell_w, y1, 1, 1))
