"""The rooms of the house import one way only (`tools/layers.py`): the real code, and the checker
itself catching arrows added the wrong way in a synthetic tree."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from tools.layers import ROOT, Import, scan, table, violations, wrong_arrow


@pytest.fixture(scope="module")
def house() -> list[Import]:
    """Every import in uavmon/, sitl_mock/ and tools/, read once."""
    return scan()


def test_every_import_in_uavmon_sitl_mock_and_tools_runs_downhill(house):
    broken = violations(house)
    assert not broken, "imports that run the wrong way:\n" + "\n".join(broken)


def test_the_scan_reads_real_files_including_lazy_imports_and_registries(house):
    imports = house
    fly_cli = [imp for imp in imports if imp.importer == "uavmon.cli.fly"]
    # uavmon-fly imports its flight loop inside a function: the scan still sees it
    assert any(imp.imported == "uavmon.fly.loop" for imp in fly_cli)
    # the planners' registry names its modules for importlib
    assert any(imp.importer == "uavmon.planners" and imp.imported == "uavmon.planners.mdp" for imp in imports)
    assert table(imports)["base"] == set()


def write_tree(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")


def test_a_wrong_arrow_is_reported_with_file_line_and_rule(tmp_path):
    write_tree(tmp_path, {
        "uavmon/__init__.py": "",
        "uavmon/model/__init__.py": "",
        "uavmon/model/grid.py": "import math\n\nfrom uavmon.errors import BadInput\n",
        "uavmon/model/voi.py": """\
            from uavmon.model.grid import Grid


            def value():
                from uavmon.sim.engine import run  # lazy, and upwards
                return run
            """,
        "uavmon/mission/__init__.py": "",
        "uavmon/mission/mission.py": "from uavmon.mavlink import wire\n",
        "uavmon/mavlink/__init__.py": "",
        "uavmon/mavlink/wire.py": "from ..mission import mission\n",
        "uavmon/planners/__init__.py": 'REGISTRY = {"mdp": "uavmon.cli.fly:main"}  # for importlib\n',
        "uavmon/sim/__init__.py": """\
            import importlib


            def command(name):
                return importlib.import_module(f"uavmon.cli.{name}")
            """,
        "uavmon/gadgets/__init__.py": "",
        "uavmon/gadgets/gizmo.py": "from uavmon.model import voi\n",
        "sitl_mock/__init__.py": "",
        "sitl_mock/vehicle.py": "from uavmon.mavlink.wire import mavlink\nfrom uavmon.fly import loop\n",
        "uavmon/cli/__init__.py": "",
        "uavmon/cli/fly.py": "import sitl_mock.vehicle\n",
        "tools/bench.py": "from tests.kit import helper\nfrom uavmon.cli import fly\n",
        "tests/kit.py": "from uavmon.cli import fly\n",
    })
    broken = violations(scan(tmp_path, ("uavmon", "sitl_mock", "tools", "tests")))
    found = {line.split(": ", 1)[0].removeprefix(str(tmp_path) + "/"): line for line in broken}
    assert set(found) == {
        "uavmon/model/voi.py:5", "uavmon/mission/mission.py:1", "uavmon/gadgets/gizmo.py:1",
        "sitl_mock/vehicle.py:2", "uavmon/cli/fly.py:1", "tools/bench.py:1",
        "uavmon/planners/__init__.py:1", "uavmon/sim/__init__.py:5",
    }, broken
    assert "uavmon.model.voi → uavmon.sim.engine (model → sim): model sits below sim" in found[
        "uavmon/model/voi.py:5"]
    assert "uavmon.mission.mission → uavmon.mavlink (mission → mavlink)" in found[
        "uavmon/mission/mission.py:1"]
    assert "uavmon.gadgets.gizmo is in no room" in found["uavmon/gadgets/gizmo.py:1"]
    assert "sitl_mock may import only" in found["sitl_mock/vehicle.py:2"]
    assert "may import sitl_mock" in found["uavmon/cli/fly.py:1"]
    assert "tools must not import tests" in found["tools/bench.py:1"]
    assert "uavmon.planners → uavmon.cli.fly (planners → cli)" in found["uavmon/planners/__init__.py:1"]
    assert "uavmon.sim → uavmon.cli (sim → cli)" in found["uavmon/sim/__init__.py:5"]


def test_the_rules_allow_downhill_and_refuse_uphill():
    def arrow(importer: str, imported: str) -> str | None:
        return wrong_arrow(Import(ROOT / "x.py", 1, importer, imported))

    assert arrow("uavmon.mavlink.link", "uavmon.mission.items") is None
    assert arrow("uavmon.mission.items", "uavmon.mavlink.link") is not None
    assert arrow("uavmon.sweep.worker", "uavmon.sim.scenario_options") is None
    assert arrow("uavmon.sweep.worker", "uavmon.cli.scenario") is not None
    assert arrow("uavmon.model.grid", "uavmon.errors") is None
    assert arrow("uavmon.errors", "uavmon.model.grid") is not None
    assert arrow("uavmon.__main__", "uavmon.cli.main") is None
    assert arrow("sitl_mock.vehicle", "uavmon.mavlink.wire") is None
    assert arrow("sitl_mock.vehicle", "uavmon.sim.engine") is not None
    assert arrow("uavmon.cli.mock_radio", "sitl_mock.lossy_proxy") is None
    assert arrow("tests.test_x", "tools.layers") is None
    assert arrow("uavmon.fly.loop", "numpy") is None
