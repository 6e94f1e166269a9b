"""A sweep's specification and its cells: datasets × the cross product of the swept values.

A cell is one point of that product on one dataset: a complete, validated `ScenarioOptions`
(the same object `uavmon simulate` builds from the same options). Its id is a hash of those
options, so the same cell has the same id in any sweep that contains it; `--resume` and the
tables key runs by (cell, planner, run).

A dataset may carry options of its own after `@`, for datasets that need different spans:
`--dataset ../shared/datasets/buffalo.csv@hours=700,align-starts`. They override the fixed
options for that dataset only and may not also be swept.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from uavmon.errors import BadInput
from uavmon.sim.scenario_options import DEFAULT_DATASET, ScenarioOptions, scenario_options
from uavmon.sweep.values import FLAGS, SWEEPABLE, expand_values, param_name, parse_param

MAX_RUNS = 1_000_000


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its canonical name, VALUES as typed, and the values it expands to."""

    name: str
    text: str
    values: tuple[str, ...]


@dataclass(frozen=True)
class DatasetEntry:
    """A --dataset value: the dataset and the options it carries after `@`."""

    text: str
    dataset: str
    overrides: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Cell:
    """One scenario of the sweep; every planner runs `runs` seeds of it."""

    cell: str
    dataset: str
    values: tuple[tuple[str, str], ...]  # the swept parameters' values, in axis order
    options: ScenarioOptions

    def describe(self) -> str:
        """`dataset=zebra epsilon=0.2 grid=4`, for messages."""
        return " ".join([f"dataset={self.dataset}", *(f"{k}={v}" for k, v in self.values)])


@dataclass(frozen=True)
class SweepSpec:
    datasets: tuple[DatasetEntry, ...]
    axes: tuple[Axis, ...]
    planners: tuple[str, ...]
    runs: int
    fixed: tuple[tuple[str, Any], ...]  # the non-swept scenario options (argparse dest -> value)
    cells: tuple[Cell, ...]

    @property
    def n_runs(self) -> int:
        return len(self.cells) * len(self.planners) * self.runs

    def to_json(self) -> dict[str, Any]:
        """The full specification, for the manifest."""
        return {
            "datasets": [d.text for d in self.datasets],
            "params": {a.name: {"text": a.text, "values": list(a.values)} for a in self.axes},
            "planners": list(self.planners),
            "runs": self.runs,
            "fixed": dict(self.fixed),
            "cells": [{"cell": c.cell, "dataset": c.dataset, "values": dict(c.values),
                       "options": options_record(c.options)} for c in self.cells],
        }


def options_record(options: ScenarioOptions) -> dict[str, Any]:
    """The options as JSON; the vehicle only when it is not the paper's unlimited UAV, so
    that the ids and manifests of the paper's sweeps stay what they were."""
    data = asdict(options)
    del data["vehicle"]
    if options.vehicle != ScenarioOptions().vehicle:
        data["vehicle"] = options.vehicle.to_dict()
    return data


def cell_id(options: ScenarioOptions) -> str:
    """A stable id of a scenario: the first 12 hex digits of the SHA-1 of its options."""
    text = json.dumps(options_record(options), sort_keys=True, allow_nan=False)
    return hashlib.sha1(text.encode("utf-8")).hexdigest()[:12]


def build_spec(args: argparse.Namespace, defaults: dict[str, Any], planners: list[str],
               runs: int) -> SweepSpec:
    """The sweep of parsed `uavmon sweep` options.

    `defaults` holds the scenario options' real defaults: the sweep parser leaves them None so
    that an option given explicitly and also swept can be refused.
    """
    axes = _axes(args.param or [])
    explicit = {dest for dest in defaults if getattr(args, dest) not in (None, False)}
    for axis in axes:
        if SWEEPABLE[axis.name] in explicit:
            raise BadInput(f"--param {axis.name}={axis.text}: --{axis.name} is also given; "
                           "either sweep it or fix it")
    base = {dest: getattr(args, dest) if dest in explicit else defaults[dest] for dest in defaults}
    entries = [dataset_entry(text) for text in (args.dataset or [DEFAULT_DATASET])]
    swept = {a.name for a in axes}
    for entry in entries:
        for name, _ in entry.overrides:
            if name in swept:
                raise BadInput(f"--dataset {entry.text}: {name} is also swept by --param")
    _check_each_value(axes, base)
    cells = _cells(entries, axes, base)
    total = len(cells) * len(planners) * runs
    if total > MAX_RUNS:
        raise BadInput(f"the sweep has {total} runs ({len(cells)} cells x {len(planners)} planners x {runs} "
                       f"runs); at most {MAX_RUNS}")
    fixed = tuple((dest, base[dest]) for dest in defaults if dest not in {SWEEPABLE[n] for n in swept})
    return SweepSpec(tuple(entries), tuple(axes), tuple(planners), runs, fixed, tuple(cells))


def dataset_entry(text: str) -> DatasetEntry:
    """`PATH`, or `PATH@name=value,flag,...` (a file whose name holds `@` is taken whole)."""
    raw = str(text).strip()
    if not raw:
        raise BadInput("--dataset: empty; expected zebra, tortoise or the path of a Movebank CSV")
    if "@" not in raw or Path(raw).exists():
        return DatasetEntry(raw, raw)
    dataset, _, rest = raw.rpartition("@")
    where = f"--dataset {raw}"
    if not dataset.strip():
        raise BadInput(f"{where}: no dataset before '@'")
    overrides: dict[str, str] = {}
    for item in rest.split(","):
        key, sep, value = item.partition("=")
        name = param_name(key, where)
        if name in overrides:
            raise BadInput(f"{where}: {name} is given twice")
        if not sep and name not in FLAGS:
            raise BadInput(f"{where}: {name} needs a value ({name}=VALUE)")
        values = expand_values(name, value if sep else "true", where)
        if len(values) != 1:
            raise BadInput(f"{where}: one value per dataset option, got {value!r} for {name}")
        overrides[name] = values[0]
    return DatasetEntry(raw, dataset.strip(), tuple(overrides.items()))


def _axes(params: list[str]) -> list[Axis]:
    axes: list[Axis] = []
    for text in params:
        name, values = parse_param(text)
        if any(a.name == name for a in axes):
            raise BadInput(f"--param {text}: {name} is swept twice; list all its values in one --param")
        axes.append(Axis(name, text.partition("=")[2].strip(), tuple(values)))
    return axes


def _namespace(base: dict[str, Any], dataset: str, settings: list[tuple[str, str]]) -> argparse.Namespace:
    """The options simulate would have parsed for this dataset and these parameter values."""
    ns = argparse.Namespace(**base, dataset=dataset)
    for name, value in settings:
        setattr(ns, SWEEPABLE[name], value == "true" if name in FLAGS else value)
    return ns


def _check_each_value(axes: list[Axis], base: dict[str, Any]) -> None:
    """Each swept value alone, so a bad one is named with the --param it came from."""
    for axis in axes:
        for value in axis.values:
            try:
                scenario_options(_namespace(base, DEFAULT_DATASET, [(axis.name, value)]))
            except BadInput as exc:
                raise BadInput(f"--param {axis.name}={axis.text}: {exc}") from None


def _cells(entries: list[DatasetEntry], axes: list[Axis], base: dict[str, Any]) -> list[Cell]:
    cells: list[Cell] = []
    seen: dict[str, Cell] = {}
    for entry in entries:
        for combo in itertools.product(*(a.values for a in axes)):
            values = tuple(zip((a.name for a in axes), combo, strict=True))
            try:
                options = scenario_options(_namespace(base, entry.dataset, [*entry.overrides, *values]))
            except BadInput as exc:
                where = " ".join([f"--dataset {entry.text}", *(f"{k}={v}" for k, v in values)])
                raise BadInput(f"{where}: {exc}") from None
            cell = Cell(cell_id(options), entry.dataset, values, options)
            if cell.cell in seen:
                raise BadInput(f"{cell.describe()} is the same scenario as {seen[cell.cell].describe()}")
            seen[cell.cell] = cell
            cells.append(cell)
    return cells
