"""Travel time between cells in whole rounds: the one rule the simulator and planners share.

A leg of d metres takes ceil(d / (speed · round)) rounds, at least one (a stay hovers for one
round); a leg within `LEG_TOL_M` of k rounds' flight takes k rounds. Planners that reason
about travel time use this table, so what they plan is what the simulator flies.
"""

from __future__ import annotations

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams

LEG_TOL_M = 1e-6


def leg_rounds(grid: Grid, params: ModelParams) -> np.ndarray:
    """(n_cells, n_cells) int64: rounds to fly from cell i to cell j (1 for i == j)."""
    step = params.speed_mps * params.round_s
    rounds = np.ceil((grid.distances - LEG_TOL_M) / step).astype(np.int64)
    return np.maximum(rounds, 1)
