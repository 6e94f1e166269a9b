"""Sample missions for the mission-file tests: built by the real builder over a real grid."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from uavmon.geo import DEFAULT_ORIGIN, NetworkArea
from uavmon.mission.builder import MissionOptions, build_mission
from uavmon.mission.mission import Mission
from uavmon.model.grid import Grid

REPO_ROOT = Path(__file__).resolve().parents[1]

# A boustrophedon over a 4x4 grid, back to the start, with one "stay" (cell 5 twice).
SERPENTINE = [0, 1, 2, 3, 7, 6, 5, 5, 4, 8, 9, 10, 11, 15, 14, 13, 12, 0]


def area_4x4(origin: tuple[float, float] = DEFAULT_ORIGIN, side_m: float = 100_000.0) -> NetworkArea:
    return NetworkArea.at(Grid.square(4, side_m), *origin)


def sample_mission(**options: object) -> Mission:
    """The serpentine tour with hold, radius and a known home altitude (options override)."""
    settings: dict[str, object] = {"hold_s": 30.0, "accept_radius_m": 20.0, "home_alt_amsl_m": 1745.0}
    settings.update(options)
    return build_mission(SERPENTINE, area_4x4(), MissionOptions(**settings))


def run_uavmon(*args: str, cwd: Path = REPO_ROOT) -> subprocess.CompletedProcess[str]:
    """`python -m uavmon ARGS` from the repo root, as a user runs it."""
    env = {"PYTHONPATH": str(REPO_ROOT), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)
