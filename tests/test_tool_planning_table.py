"""`tools/planning_table.py` refuses, in one line and with status 2, to read kept cells that
are not there or to render planners a kept cell was not flown with."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "planning_table.py"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, timeout=120)


def test_a_missing_kept_cell_is_one_line_and_status_2(tmp_path):
    done = run("--out", str(tmp_path), "--datasets", "zebra", "--grids", "4", "--readme", "harvest")
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "zebra_4x4.json" in done.stderr and "Traceback" not in done.stderr


def test_a_planner_the_kept_cell_was_not_flown_with_is_named(tmp_path):
    flown = {"voi": 1.0, "collected": 1.0, "median_delay": 1.0}
    cell = {"dataset": "zebra", "grid": 4, "events": 1, "window_hours": 12.0, "window_events": 1,
            "full": {"mdp": flown, "clairvoyant": flown}, "window": {"mdp": flown, "clairvoyant": flown}}
    (tmp_path / "zebra_4x4.json").write_text(json.dumps(cell))
    done = run("--out", str(tmp_path), "--datasets", "zebra", "--grids", "4", "--render",
               "--planners", "mdp,harvest")
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "has no harvest" in done.stderr and "--add" in done.stderr
    assert not (tmp_path / "table.md").exists()
