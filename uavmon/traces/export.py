"""Write tracks as a Movebank CSV, so built-in data opens in a user's own tools.

Coordinates are written with Python's shortest round-trip repr and times to the
millisecond, so reading the file back gives the same arrays (times exactly when they are
whole milliseconds, as every built-in dataset's are).
"""

from __future__ import annotations

import csv
import gzip
import io
from pathlib import Path

import numpy as np

from uavmon.atomic import atomic_open
from uavmon.traces.movebank import INDIVIDUAL, LATITUDE, LONGITUDE, TIMESTAMP
from uavmon.traces.raw import RawTracks


def movebank_timestamps(time_s: np.ndarray) -> np.ndarray:
    """Movebank's ``YYYY-MM-DD HH:MM:SS.fff`` (UTC) strings of Unix seconds."""
    ms = np.round(np.asarray(time_s) * 1000.0).astype("datetime64[ms]")
    return np.char.replace(np.datetime_as_string(ms, unit="ms"), "T", " ")


def write_movebank(raw: RawTracks, path: str | Path) -> None:
    """Atomically write `raw` as a Movebank CSV (header, then one row per fix).

    A name ending in ``.gz`` gets a gzip-compressed file (which `read_movebank` reads).
    """
    stamps = movebank_timestamps(raw.time_s)
    names = np.array(raw.names, dtype=object)[raw.animal] if raw.n_fixes else []
    with atomic_open(path, "wb", encoding=None) as binary:
        sink = gzip.GzipFile(fileobj=binary, mode="wb", mtime=0) if str(path).endswith(".gz") else binary
        handle = io.TextIOWrapper(sink, encoding="utf-8", newline="")
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow((TIMESTAMP, LONGITUDE, LATITUDE, INDIVIDUAL))
        writer.writerows(zip(stamps.tolist(), map(repr, raw.lon_deg.tolist()),
                             map(repr, raw.lat_deg.tolist()), names, strict=True))
        handle.flush()
        handle.detach()  # leave closing the file to atomic_open
        if sink is not binary:
            sink.close()
