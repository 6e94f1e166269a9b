"""A small sweep shared by the sweep tests, and the real `uavmon` process to run it in."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from sim_kit import REPO_ROOT

# 4 cells (ε × grid) x 2 planners x 2 runs over 6 simulated hours: seconds, not minutes.
SMALL = ["--dataset", "zebra:days=1", "--hours", "6", "--param", "epsilon=0:0.5:0.5", "--param", "grid=2..3",
         "--planner", "mdp,tsp", "--runs", "2", "--no-progress"]
SMALL_RUNS = 16
SMALL_HOURS = 6
TABLES = ("runs.csv", "voi_curve.csv")


def uavmon_env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))


def uavmon(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=REPO_ROOT, env=uavmon_env(),
                          capture_output=True, text=True, timeout=timeout)


def start_uavmon(*args: str, **popen: object) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "uavmon", *args], cwd=REPO_ROOT, env=uavmon_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


def manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def cell_of(out: Path, **values: str) -> str:
    """The id of the cell whose swept values are `values`."""
    (cell,) = [c["cell"] for c in manifest(out)["spec"]["cells"] if c["values"] == values]
    return cell


def outputs(out: Path) -> dict[str, bytes]:
    """The files that must not depend on the executor: tables and per-cell JSON."""
    files = {name: (out / name).read_bytes() for name in TABLES}
    files.update({f"cells/{p.name}": p.read_bytes() for p in sorted((out / "cells").glob("*.json"))})
    return files


_MEMO: dict[str, Path] = {}


def small_sweep_dir(tmp_path_factory) -> Path:
    """The SMALL sweep on 2 local worker processes, run once per test session."""
    from uavmon.cli.main import main

    if "small" not in _MEMO:
        out = tmp_path_factory.mktemp("small") / "sweep"
        assert main(["sweep", *SMALL, "--workers", "2", "--out", str(out)]) == 0
        _MEMO["small"] = out
    return _MEMO["small"]
