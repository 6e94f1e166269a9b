"""Animal tracks in the network frame: the one shape every trace source is turned into.

Fixes of all animals in flat numpy arrays (no per-fix Python objects), sorted by animal
then time. Times are seconds on the simulation clock (t = 0 is the simulation start);
positions are ENU metres in the network frame (see `uavmon.model.grid`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Tracks:
    """GPS fixes of several animals, projected into the network area."""

    animal: np.ndarray  # int32 index into `names`, one per fix
    t_s: np.ndarray  # float64 seconds on the simulation clock
    x_m: np.ndarray  # float64 ENU east
    y_m: np.ndarray  # float64 ENU north
    names: list[str]
    source: str = ""
    skipped: dict[str, int] = field(default_factory=dict)  # reason -> rows skipped on reading

    def __post_init__(self) -> None:
        self.animal = np.ascontiguousarray(self.animal, dtype=np.int32)
        self.t_s = np.ascontiguousarray(self.t_s, dtype=np.float64)
        self.x_m = np.ascontiguousarray(self.x_m, dtype=np.float64)
        self.y_m = np.ascontiguousarray(self.y_m, dtype=np.float64)
        n = len(self.t_s)
        if not (len(self.animal) == len(self.x_m) == len(self.y_m) == n):
            raise ValueError("track arrays must have equal lengths")
        if not sorted_by_animal_time(self.animal, self.t_s):
            order = np.lexsort((self.t_s, self.animal))
            self.animal, self.t_s = self.animal[order], self.t_s[order]
            self.x_m, self.y_m = self.x_m[order], self.y_m[order]

    @property
    def n_fixes(self) -> int:
        return len(self.t_s)

    @property
    def n_animals(self) -> int:
        return len(self.names)

    @property
    def duration_s(self) -> float:
        return float(self.t_s.max() - self.t_s.min()) if self.n_fixes else 0.0

    def animal_slices(self) -> list[slice]:
        """The slice of the flat arrays that holds each animal's fixes (by animal index)."""
        bounds = np.searchsorted(self.animal, np.arange(self.n_animals + 1))
        return [slice(int(bounds[i]), int(bounds[i + 1])) for i in range(self.n_animals)]

    def until(self, t_end_s: float) -> Tracks:
        """Only the fixes at or before `t_end_s` (the `--hours` cut)."""
        keep = self.t_s <= t_end_s
        return Tracks(self.animal[keep], self.t_s[keep], self.x_m[keep], self.y_m[keep],
                      list(self.names), self.source, dict(self.skipped))

    def positions_at(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each animal's position at each time, linearly interpolated between its fixes.

        Returns (x, y, valid) of shape (n_animals, len(times)); `valid` is False before an
        animal's first fix and after its last one (it is not in the network then).
        """
        times = np.asarray(times_s, dtype=float)
        xs = np.full((self.n_animals, len(times)), np.nan)
        ys = np.full_like(xs, np.nan)
        valid = np.zeros(xs.shape, dtype=bool)
        for i, sl in enumerate(self.animal_slices()):
            t = self.t_s[sl]
            if len(t) == 0:
                continue
            inside = (times >= t[0]) & (times <= t[-1])
            xs[i] = np.interp(times, t, self.x_m[sl])
            ys[i] = np.interp(times, t, self.y_m[sl])
            valid[i] = inside
        return xs, ys, valid


def sorted_by_animal_time(animal: np.ndarray, t: np.ndarray) -> bool:
    """True when fixes are already ordered by animal, then time: an O(n) check, no sort
    (13 M fixes from a generator come sorted; sorting them again costs a second)."""
    if len(animal) < 2:
        return True
    if not np.all(animal[1:] >= animal[:-1]):
        return False
    return bool(np.all((t[1:] >= t[:-1]) | (animal[1:] != animal[:-1])))
