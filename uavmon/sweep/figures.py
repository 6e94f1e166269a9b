"""The paper's parameter figures from a sweep's tables: the impact of ε, of the grid, or of any
swept parameter on the VoI collected by simulation time.

One figure per dataset, swept parameter and planner (`<dataset>_<param>[_<planner>].png`
and `.svg`). Left: cumulative VoI by hour, mean over runs, one line per value. Right: the
final VoI, mean ± std over runs, against the value. A parameter counts as swept for a
dataset when its column takes more than one value there; the other swept parameters are
held at the paper's setting (4×4, ε = 0.2, …) when the sweep has it, else at their smallest
value, and the title says where.
"""

from __future__ import annotations

import io
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uavmon.atomic import write_bytes
from uavmon.sim.scenario_options import ScenarioOptions

# Table column -> (label in figures, the paper's setting or None).
_DEFAULTS = ScenarioOptions()
PARAMETERS: dict[str, tuple[str, Any]] = {
    "epsilon": ("ε", _DEFAULTS.epsilon),
    "grid": ("grid", f"{_DEFAULTS.rows}x{_DEFAULTS.cols}"),
    "gamma": ("γ", _DEFAULTS.gamma),
    "hours": ("span (h)", None),
    "area_km": ("area (km)", f"{_DEFAULTS.area_w_km:g}x{_DEFAULTS.area_h_km:g}"),
    "seed": ("seed", _DEFAULTS.seed),
    "dt_stay_min": ("Δt stay (min)", _DEFAULTS.dt_stay_min),
    "align_starts": ("aligned starts", False),
    "true_scale": ("true scale", False),
    "keep_aspect": ("keep aspect", False),
}


@dataclass
class Series:
    """The runs of one cell and planner: per-run final VoI and cumulative curves."""

    value: Any
    finals: list[float]
    curves: list[np.ndarray]


def write_sweep_figures(runs: dict[str, list[Any]], curves: dict[str, list[Any]], out_dir: Path,
                        formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Write every figure of the sweep in `runs`/`curves` (the tables' columns) into `out_dir`."""
    import matplotlib

    matplotlib.use("Agg")
    rows = _rows(runs)
    by_run = _curves_by_run(curves)
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    written: list[Path] = []
    for dataset in dict.fromkeys(r["dataset"] for r in rows):
        mine = [r for r in rows if r["dataset"] == dataset]
        swept = [p for p in PARAMETERS if len({r[p] for r in mine}) > 1]
        for param in swept:
            held = {q: _reference(q, {r[q] for r in mine}) for q in swept if q != param}
            for planner in planners:
                chosen = [r for r in mine
                          if r["planner"] == planner and all(r[q] == v for q, v in held.items())]
                series = _series(chosen, param, by_run)
                if not series:
                    continue
                stem = _slug(dataset) + f"_{param}" + (f"_{_slug(planner)}" if len(planners) > 1 else "")
                title = _title(dataset, param, planner, held, chosen)
                written += _render(series, param, title, out_dir / stem, formats)
    return written


def _rows(runs: dict[str, list[Any]]) -> list[dict[str, Any]]:
    n = len(runs["cell"])
    rows = [{name: column[i] for name, column in runs.items()} for i in range(n)]
    for row in rows:
        row["area_km"] = f"{row['area_w_km']:g}x{row['area_h_km']:g}"
    return rows


def _curves_by_run(curves: dict[str, list[Any]]) -> dict[tuple[str, str, int], np.ndarray]:
    """(cell, planner, run) -> cumulative VoI by hour (rows may come in any order)."""
    parts: dict[tuple[str, str, int], list[tuple[int, float]]] = defaultdict(list)
    columns = (curves[name] for name in ("cell", "planner", "run", "hour", "voi_cumulative"))
    for cell, planner, run, hour, value in zip(*columns, strict=True):
        parts[(cell, planner, run)].append((hour, value))
    return {key: np.array([v for _, v in sorted(points)]) for key, points in parts.items()}


def _reference(param: str, values: set[Any]) -> Any:
    paper = PARAMETERS[param][1]
    return paper if paper in values else min(values, key=_order_key)


def _order_key(value: Any) -> Any:
    """Grids by cell count then rows; everything else by value."""
    if isinstance(value, str) and re.fullmatch(r"\d+(\.\d+)?x\d+(\.\d+)?", value):
        a, b = (float(x) for x in value.split("x"))
        return (a * b, a)
    return (value, 0)


def _series(rows: list[dict[str, Any]], param: str,
            by_run: dict[tuple[str, str, int], np.ndarray]) -> list[Series]:
    groups: dict[Any, Series] = {}
    for r in rows:
        curve = by_run.get((r["cell"], r["planner"], r["run"]))
        if curve is None:
            continue
        s = groups.setdefault(r[param], Series(r[param], [], []))
        s.finals.append(r["voi_total"])
        s.curves.append(curve)
    return [groups[v] for v in sorted(groups, key=_order_key)]


def _value_label(param: str, value: Any) -> str:
    if param == "grid":
        return str(value).replace("x", "×")
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _title(dataset: str, param: str, planner: str, held: dict[str, Any], rows: list[dict[str, Any]]) -> str:
    label = Path(dataset).name if ("/" in dataset or dataset.endswith((".csv", ".gz", ".zip"))) else dataset
    fixed = [f"{PARAMETERS[q][0]} {_value_label(q, v)}" for q, v in held.items()]
    runs = sorted({r["run"] for r in rows})
    parts = [planner, *fixed, f"{len(runs)} runs"]
    return f"{label}: impact of {PARAMETERS[param][0]} on VoI ({', '.join(parts)})"


def _render(series: list[Series], param: str, title: str, stem: Path, formats: tuple[str, ...]) -> list[Path]:
    import matplotlib.pyplot as plt

    name = PARAMETERS[param][0]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.5), dpi=110,
                                      gridspec_kw={"width_ratios": [3, 2]})
    try:
        colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(series)))
        for s, colour in zip(series, colours, strict=True):
            length = min(len(c) for c in s.curves)
            mean = np.mean([c[:length] for c in s.curves], axis=0)
            left.plot(np.arange(1, length + 1), mean, color=colour,
                      label=f"{name} = {_value_label(param, s.value)} (n = {len(s.curves)})")
        left.set_xlabel("simulation time (hours)")
        left.set_ylabel("cumulative VoI collected (mean over runs)")
        left.legend(fontsize=8)
        left.grid(alpha=0.3)
        positions = np.arange(len(series))
        means = [float(np.mean(s.finals)) for s in series]
        stds = [float(np.std(s.finals, ddof=1)) if len(s.finals) > 1 else 0.0 for s in series]
        right.errorbar(positions, means, yerr=stds, fmt="o-", capsize=4, color="tab:blue",
                       label="mean ± std over runs")
        right.set_xticks(positions, [_value_label(param, s.value) for s in series])
        right.set_xlabel(name)
        right.set_ylabel("total VoI at the end")
        right.legend(fontsize=8)
        right.grid(alpha=0.3)
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        written = []
        for fmt in formats:
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, **({"metadata": {"Date": None}} if fmt == "svg" else {}))
            path = stem.with_suffix(f".{fmt}")
            write_bytes(path, buf.getvalue())
            written.append(path)
        return written
    finally:
        plt.close(fig)


def _slug(text: str) -> str:
    path = Path(text)
    base = path.stem if path.suffix in (".csv", ".gz", ".zip") else text
    base = base.removesuffix(".csv")
    return re.sub(r"[^A-Za-z0-9.-]+", "_", base).strip("_") or "dataset"
