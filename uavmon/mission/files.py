"""Mission files by format: pick the format from the extension, read, write, say what is lost.

`read_mission(path)` and `write_mission(path, mission)` are what the CLI (and `mission
upload/download`) use. Each format declares which parts of a `Mission` it can carry, so a
conversion can say what the target drops instead of inventing it.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from uavmon.errors import BadInput
from uavmon.mission.mission import Mission

# Parts of a Mission beyond its items that a format may or may not carry.
PART_NAMES: dict[str, str] = {
    "home_alt": "the home altitude",
    "fence": "the geofence polygon",
    "speeds": "the cruise/hover speeds",
    "firmware": "the firmware type",
    "cells": "the grid cell outlines",
}


@dataclass(frozen=True)
class MissionFormat:
    """One file format: its name, extensions, reader/writer (module:function) and parts."""

    name: str
    extensions: tuple[str, ...]
    module: str
    reader: str
    writer: str
    carries: frozenset[str]

    def _function(self, name: str) -> Callable:
        return getattr(importlib.import_module(self.module), name)

    def read(self, path: str | os.PathLike[str]) -> Mission:
        return self._function(self.reader)(path)

    def write(self, path: str | os.PathLike[str], mission: Mission) -> None:
        self._function(self.writer)(path, mission)


FORMATS: dict[str, MissionFormat] = {
    f.name: f
    for f in (
        MissionFormat("waypoints", (".waypoints",), "uavmon.mission.waypoints", "read_waypoints",
                      "write_waypoints", frozenset({"home_alt"})),
        MissionFormat("plan", (".plan",), "uavmon.mission.qgc_plan", "read_plan", "write_plan",
                      frozenset({"home_alt", "fence", "speeds", "firmware"})),
        MissionFormat("geojson", (".geojson",), "uavmon.mission.geojson", "read_geojson", "write_geojson",
                      frozenset(PART_NAMES)),
        MissionFormat("kml", (".kml",), "uavmon.mission.kml", "read_kml", "write_kml", frozenset(PART_NAMES)),
    )
}


def format_names() -> list[str]:
    return list(FORMATS)


def format_of(path: str | os.PathLike[str], explicit: str | None = None) -> MissionFormat:
    """The format named by `explicit` (e.g. --format), else the one of the path's extension."""
    if explicit is not None:
        try:
            return FORMATS[explicit]
        except KeyError:
            choices = ", ".join(FORMATS)
            raise BadInput(f"--format: unknown format {explicit!r} (choose from {choices})") from None
    suffix = Path(path).suffix.lower()
    for fmt in FORMATS.values():
        if suffix in fmt.extensions:
            return fmt
    known = ", ".join(ext for f in FORMATS.values() for ext in f.extensions)
    raise BadInput(f"{path}: unknown mission file extension {suffix or '(none)'!r} (known: {known})")


def read_mission(path: str | os.PathLike[str], fmt: str | None = None) -> Mission:
    """Read and validate a mission file; malformed input raises BadInput with file:line."""
    return format_of(path, fmt).read(path)


def write_mission(path: str | os.PathLike[str], mission: Mission, fmt: str | None = None) -> None:
    """Write `mission` atomically in the format of `path` (or `fmt`)."""
    format_of(path, fmt).write(path, mission)


def parts_of(mission: Mission) -> set[str]:
    """The optional parts `mission` actually has."""
    present = set()
    if mission.home is not None and mission.home.alt_amsl_m is not None:
        present.add("home_alt")
    if mission.fence:
        present.add("fence")
    if mission.cruise_speed_mps is not None or mission.hover_speed_mps is not None:
        present.add("speeds")
    if mission.firmware is not None:
        present.add("firmware")
    if mission.cells:
        present.add("cells")
    return present


def lost_parts(mission: Mission, target: MissionFormat) -> list[str]:
    """Human names of the parts of `mission` that `target` cannot carry."""
    return [PART_NAMES[p] for p in PART_NAMES if p in parts_of(mission) - target.carries]
