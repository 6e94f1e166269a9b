"""Animal traces: Movebank CSV files and synthetic zebras/tortoises, projected into the network.

    raw = load_raw("buffalo.csv")            # or "zebra", "tortoise", "zebra:animals=1000,days=90"
    tracks = load_tracks("zebra", area_w_m=100_000, area_h_m=100_000, align_starts=True)

`load_raw` gives the fixes as recorded (`RawTracks`: WGS84, UTC); `load_tracks` puts them in
the network frame and on the simulation clock (`uavmon.model.Tracks`).
"""

from __future__ import annotations

from pathlib import Path

from uavmon.model.tracks import Tracks
from uavmon.traces.catalog import BUILTIN, DEFAULT_HOURS, builtin_name, default_hours, load_raw
from uavmon.traces.export import write_movebank
from uavmon.traces.movebank import read_movebank
from uavmon.traces.projection import project
from uavmon.traces.raw import RawTracks

__all__ = [
    "BUILTIN",
    "DEFAULT_HOURS",
    "RawTracks",
    "builtin_name",
    "default_hours",
    "load_raw",
    "load_tracks",
    "project",
    "read_movebank",
    "write_movebank",
]


def load_tracks(dataset: str | Path | RawTracks, *, area_w_m: float, area_h_m: float,
                true_scale: bool = False, align_starts: bool = False, keep_aspect: bool = False,
                seed: int = 0) -> Tracks:
    """A dataset's tracks in the W x H network (see `uavmon.traces.projection` for the fit)."""
    return project(load_raw(dataset, seed=seed), area_w_m, area_h_m, true_scale=true_scale,
                   align_starts=align_starts, keep_aspect=keep_aspect)
