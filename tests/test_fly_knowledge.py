"""`uavmon-fly --knowledge`: a flight of the mock vehicle writes what the planner learned,
the next flight reads it, and a file made for another network is refused before anything
starts (one line, exit 2)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(120)
REPO_ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ["--dataset", "zebra:animals=100", "--hours", "1", "--area-km", "10"]
FAST = ["--speedup", "1000", "--margin", "60"]


def fly(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    argv = [sys.executable, "-m", "uavmon.cli.fly", "--mock", *SCENARIO, *FAST, "--planner", "harvest",
            "--quiet"]
    return subprocess.run([*argv, *args], cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=100)


def test_a_flight_writes_its_knowledge_and_another_network_is_refused(tmp_path):
    memory = tmp_path / "memory.json"
    done = fly("--knowledge", str(memory))
    assert done.returncode == 0, done.stderr
    doc = json.loads(memory.read_text())
    assert doc["missions"] == 1 and doc["network"]["rows"] == 4 and doc["network"]["origin"] is not None
    assert sum(doc["cells"]["exposure_s"]) > 0
    refused = fly("--knowledge", str(memory), "--origin", "1.0,37.0")
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines() == [
        f"uavmon-fly: error: --knowledge: {str(memory)!r} was made for a 4x4 grid over 10x10 km at "
        f"{doc['network']['origin'][0]:.6f},{doc['network']['origin'][1]:.6f}, not a 4x4 grid over 10x10 km "
        "at 1.000000,37.000000"]
    assert json.loads(memory.read_text()) == doc
