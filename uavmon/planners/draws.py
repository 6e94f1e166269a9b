"""Random numbers for planners, drawn from their Generator in blocks.

A planner decides thousands of times per run; one `Generator.random()` call per decision
costs more than the decision itself, so the numbers come in blocks of `BLOCK` and are served
as Python floats. The sequence is still a pure function of the Generator's seed.
"""

from __future__ import annotations

import numpy as np

BLOCK = 1024


class Draws:
    """Uniform floats in [0, 1) and uniform integers, served from pre-drawn blocks."""

    __slots__ = ("_block", "_next", "_rng")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._block: list[float] = []
        self._next = 0

    def uniform(self) -> float:
        """The next uniform float in [0, 1)."""
        i = self._next
        if i == len(self._block):
            self._block = self._rng.random(BLOCK).tolist()
            i = 0
        self._next = i + 1
        return self._block[i]

    def below(self, n: int) -> int:
        """A uniform integer in [0, n)."""
        k = int(self.uniform() * n)
        return k if k < n else n - 1
