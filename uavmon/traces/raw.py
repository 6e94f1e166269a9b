"""Animal tracks as recorded: WGS84 fixes with UTC times, before any projection.

The geographic sibling of `uavmon.model.Tracks`: every source (a Movebank CSV, a synthetic
generator) yields one of these, so all of them go through the very same projection into the
network. Flat numpy arrays, sorted by animal then time; no per-fix Python objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uavmon.model.tracks import sorted_by_animal_time


@dataclass
class RawTracks:
    """GPS fixes of several animals on WGS84, times in UTC seconds since the Unix epoch."""

    animal: np.ndarray  # int32 index into `names`, one per fix
    time_s: np.ndarray  # float64 Unix seconds (UTC)
    lat_deg: np.ndarray  # float64 WGS84 latitude
    lon_deg: np.ndarray  # float64 WGS84 longitude
    names: list[str]
    source: str = ""
    skipped: dict[str, int] = field(default_factory=dict)  # reason -> rows left out on reading

    def __post_init__(self) -> None:
        self.animal = np.ascontiguousarray(self.animal, dtype=np.int32)
        self.time_s = np.ascontiguousarray(self.time_s, dtype=np.float64)
        self.lat_deg = np.ascontiguousarray(self.lat_deg, dtype=np.float64)
        self.lon_deg = np.ascontiguousarray(self.lon_deg, dtype=np.float64)
        n = len(self.time_s)
        if not (len(self.animal) == len(self.lat_deg) == len(self.lon_deg) == n):
            raise ValueError("track arrays must have equal lengths")
        if n and (self.animal.min() < 0 or self.animal.max() >= len(self.names)):
            raise ValueError("animal index outside the list of names")
        if not sorted_by_animal_time(self.animal, self.time_s):
            order = np.lexsort((self.time_s, self.animal))
            self.animal, self.time_s = self.animal[order], self.time_s[order]
            self.lat_deg, self.lon_deg = self.lat_deg[order], self.lon_deg[order]

    @property
    def n_fixes(self) -> int:
        return len(self.time_s)

    @property
    def n_animals(self) -> int:
        return len(self.names)

    def animal_bounds(self) -> np.ndarray:
        """Index bounds of each animal's fixes: animal i holds [bounds[i], bounds[i+1])."""
        return np.searchsorted(self.animal, np.arange(self.n_animals + 1))

    def first_fix_times(self) -> np.ndarray:
        """Each animal's earliest fix time (NaN for an animal without fixes)."""
        bounds = self.animal_bounds()
        first = np.full(self.n_animals, np.nan)
        has = bounds[1:] > bounds[:-1]
        first[has] = self.time_s[bounds[:-1][has]]
        return first

