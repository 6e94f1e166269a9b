"""What a planner knows of the cells, carried from one mission to the next (`--knowledge FILE`).

An operator who flies the same network every day should not learn the hot cells again every
morning. A planner that keeps knowledge (`KeepsKnowledge`) hands out, at a mission's end, each
cell's Gamma-Poisson sufficient statistics: the events seen, their IR, and the seconds of
history observed. They are the posterior of each cell's event rate — shape = prior events +
events, rate = prior exposure + exposure — so the file holds the rates *and* how sure they
are (the mean and standard deviation per hour are written beside them for a reader).

The file is JSON, versioned (`KNOWLEDGE_VERSION`), written atomically, and names the network
it was made for (grid, area, and in flight the origin): loading it for another network, or a
file that is not one, is refused with one line (`BadInput`, exit 2).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from uavmon.errors import BadInput
from uavmon.model.grid import Grid

KNOWLEDGE_FORMAT = "uavmon-knowledge"
KNOWLEDGE_VERSION = 1
HOUR_S = 3600.0


@dataclass(frozen=True)
class NetworkId:
    """The network a knowledge file belongs to: the grid over the area, and (in flight) where
    it lies on Earth. Two origins are compared only when both are known."""

    rows: int
    cols: int
    area_w_m: float
    area_h_m: float
    origin: tuple[float, float] | None = None

    @classmethod
    def of(cls, grid: Grid, origin: tuple[float, float] | None = None) -> NetworkId:
        return cls(grid.rows, grid.cols, float(grid.width_m), float(grid.height_m),
                   None if origin is None else (float(origin[0]), float(origin[1])))

    def describe(self) -> str:
        where = "" if self.origin is None else f" at {self.origin[0]:.6f},{self.origin[1]:.6f}"
        area = f"{self.area_w_m / 1000:g}x{self.area_h_m / 1000:g} km"
        return f"a {self.rows}x{self.cols} grid over {area}{where}"

    def mismatch(self, other: NetworkId) -> bool:
        if (self.rows, self.cols) != (other.rows, other.cols):
            return True
        if not (math.isclose(self.area_w_m, other.area_w_m, rel_tol=1e-9)
                and math.isclose(self.area_h_m, other.area_h_m, rel_tol=1e-9)):
            return True
        if self.origin is None or other.origin is None:
            return False
        return any(abs(a - b) > 1e-7 for a, b in zip(self.origin, other.origin, strict=True))


@dataclass(frozen=True)
class CellKnowledge:
    """Per cell: events seen, their IR sum, seconds of history observed, over all missions."""

    events: np.ndarray
    ir: np.ndarray
    exposure_s: np.ndarray
    missions: int = 0

    @classmethod
    def empty(cls, n_cells: int) -> CellKnowledge:
        return cls(np.zeros(n_cells), np.zeros(n_cells), np.zeros(n_cells), 0)

    @property
    def n_cells(self) -> int:
        return len(self.events)

    def plus(self, events: np.ndarray, ir: np.ndarray, exposure_s: np.ndarray) -> CellKnowledge:
        """This knowledge and one more mission's."""
        return CellKnowledge(self.events + events, self.ir + ir, self.exposure_s + exposure_s,
                             self.missions + 1)

    def discounted(self, keep: float) -> CellKnowledge:
        """The same evidence worth `keep` of its weight (animals move between missions)."""
        return CellKnowledge(self.events * keep, self.ir * keep, self.exposure_s * keep, self.missions)


@runtime_checkable
class KeepsKnowledge(Protocol):
    """Optional: a planner that can start from earlier missions' knowledge and hand out its own."""

    def remember(self, knowledge: CellKnowledge) -> None:
        """Start every mission after the next `reset` from `knowledge`."""

    def knowledge(self) -> CellKnowledge:
        """Everything known now: the remembered missions plus this one."""

    def prior(self) -> tuple[float, float]:
        """(events per second, exposure seconds): the prior the evidence is added to."""


def keeps_knowledge(planner: object) -> bool:
    return isinstance(planner, KeepsKnowledge)


def knowledge_json(knowledge: CellKnowledge, network: NetworkId, planner: str,
                   prior: tuple[float, float]) -> str:
    """The file's text. `prior` (events per second, exposure seconds) is the planner's prior,
    used only for the readable rate and its standard deviation."""
    rate, prior_s = prior
    shape = rate * prior_s + knowledge.events
    scale = 1.0 / (prior_s + knowledge.exposure_s)
    doc: dict[str, Any] = {
        "format": KNOWLEDGE_FORMAT, "version": KNOWLEDGE_VERSION, "planner": planner,
        "network": {"rows": network.rows, "cols": network.cols, "area_w_m": network.area_w_m,
                    "area_h_m": network.area_h_m,
                    "origin": None if network.origin is None else list(network.origin)},
        "missions": knowledge.missions,
        "cells": {"events": knowledge.events.tolist(), "ir": knowledge.ir.tolist(),
                  "exposure_s": knowledge.exposure_s.tolist()},
        "rate_per_hour": (shape * scale * HOUR_S).tolist(),
        "rate_sd_per_hour": (np.sqrt(shape) * scale * HOUR_S).tolist(),
    }
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def save_knowledge(path: Path, knowledge: CellKnowledge, network: NetworkId, planner: str,
                   prior: tuple[float, float]) -> None:
    """Write the file atomically (a failed write leaves the previous one whole)."""
    from uavmon.atomic import write_text

    write_text(path, knowledge_json(knowledge, network, planner, prior))


def load_knowledge(path: Path, network: NetworkId, option: str = "--knowledge") -> CellKnowledge | None:
    """The knowledge in `path`, None if there is no such file yet (the first mission). Refuses
    (`BadInput`, one line) a corrupt file, another version, or one made for another network."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInput(f"{option}: cannot read {str(path)!r}: {exc}") from None
    where = f"{option}: {str(path)!r}"
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise BadInput(f"{where} is not a knowledge file (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("format") != KNOWLEDGE_FORMAT:
        raise BadInput(f"{where} is not a knowledge file (no \"format\": \"{KNOWLEDGE_FORMAT}\")")
    if doc.get("version") != KNOWLEDGE_VERSION:
        raise BadInput(f"{where} is knowledge version {doc.get('version')!r}; this uavmon reads "
                       f"version {KNOWLEDGE_VERSION}")
    made_for = _network_of(doc.get("network"), where)
    if made_for.mismatch(network):
        raise BadInput(f"{where} was made for {made_for.describe()}, not {network.describe()}")
    cells = doc.get("cells")
    n_cells = network.rows * network.cols
    arrays = [_cell_array(cells, key, n_cells, where) for key in ("events", "ir", "exposure_s")]
    missions = doc.get("missions")
    if type(missions) is not int or missions < 0:
        raise BadInput(f"{where}: \"missions\" must be a whole number >= 0, got {missions!r}")
    return CellKnowledge(*arrays, missions)


def _network_of(value: object, where: str) -> NetworkId:
    try:
        assert isinstance(value, dict)
        origin = value.get("origin")
        if origin is not None:
            lat, lon = (float(v) for v in origin)
            origin = (lat, lon)
        rows, cols = value["rows"], value["cols"]
        assert type(rows) is int and type(cols) is int
        return NetworkId(rows, cols, float(value["area_w_m"]), float(value["area_h_m"]), origin)
    except (AssertionError, KeyError, TypeError, ValueError):
        raise BadInput(f"{where}: \"network\" must give rows, cols, area_w_m, area_h_m and origin") from None


def _cell_array(cells: object, key: str, n_cells: int, where: str) -> np.ndarray:
    values = cells.get(key) if isinstance(cells, dict) else None
    if not isinstance(values, list) or len(values) != n_cells:
        raise BadInput(f"{where}: \"cells.{key}\" must list {n_cells} numbers")
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise BadInput(f"{where}: \"cells.{key}\" must list {n_cells} numbers") from None
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise BadInput(f"{where}: \"cells.{key}\" must hold finite numbers >= 0")
    return arr
