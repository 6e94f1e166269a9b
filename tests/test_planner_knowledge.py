"""Memory across missions: the knowledge file round-trips, and every way it can be wrong is
refused in one line with exit status 2 (`uavmon simulate --knowledge`)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from uavmon.cli.main import main
from uavmon.errors import BadInput
from uavmon.model.grid import Grid
from uavmon.planners.knowledge import (
    KNOWLEDGE_VERSION,
    CellKnowledge,
    NetworkId,
    load_knowledge,
    save_knowledge,
)

GRID = Grid(3, 2, 6000.0, 4000.0)
SIX_HOURS = ["--dataset", "zebra:days=1", "--hours", "6", "--area-km", "20"]


def sample() -> CellKnowledge:
    events = np.array([0.0, 3.0, 1.0, 0.0, 7.0, 2.0])
    exposure = np.array([3600.0, 7200.0, 0.0, 60.0, 5400.5, 1e6])
    return CellKnowledge(events, 10.0 * events, exposure, missions=4)


def test_a_knowledge_file_round_trips(tmp_path):
    path = tmp_path / "k.json"
    network = NetworkId.of(GRID, (0.25, 36.5))
    save_knowledge(path, sample(), network, "harvest", (1 / 3600, 4 * 3600))
    back = load_knowledge(path, network)
    assert back is not None and back.missions == 4
    for mine, theirs in zip((back.events, back.ir, back.exposure_s), (sample().events, sample().ir,
                                                                       sample().exposure_s), strict=True):
        np.testing.assert_array_equal(mine, theirs)
    doc = json.loads(path.read_text())
    assert doc["version"] == KNOWLEDGE_VERSION and doc["planner"] == "harvest"
    assert len(doc["rate_per_hour"]) == len(doc["rate_sd_per_hour"]) == GRID.n_cells
    # an origin is compared only when both sides know one (simulate's files have none)
    assert load_knowledge(path, NetworkId.of(GRID)) is not None
    assert load_knowledge(tmp_path / "none-yet.json", network) is None


@pytest.mark.parametrize(("edit", "message"), [
    (lambda d: d.update(version=KNOWLEDGE_VERSION + 1), "is knowledge version 2; this uavmon reads"),
    (lambda d: d.update(format="other"), "is not a knowledge file"),
    (lambda d: d["network"].update(rows=4), "was made for a 4x2 grid over 6x4 km"),
    (lambda d: d["network"].update(area_w_m=9000.0), "was made for a 3x2 grid over 9x4 km"),
    (lambda d: d["network"].update(origin=[1.0, 2.0]), "at 1.000000,2.000000, not a 3x2 grid"),
    (lambda d: d["cells"]["events"].pop(), "\"cells.events\" must list 6 numbers"),
    (lambda d: d["cells"]["ir"].__setitem__(0, -1.0), "\"cells.ir\" must hold finite numbers >= 0"),
    (lambda d: d.update(missions="two"), "\"missions\" must be a whole number"),
])
def test_a_wrong_knowledge_file_is_refused_in_one_line(tmp_path, edit, message):
    path = tmp_path / "k.json"
    network = NetworkId.of(GRID, (0.25, 36.5))
    save_knowledge(path, sample(), network, "harvest", (1 / 3600, 4 * 3600))
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(BadInput, match=r"^--knowledge: ") as refused:
        load_knowledge(path, network)
    assert message in str(refused.value) and "\n" not in str(refused.value)


def test_simulate_remembers_across_missions_and_refuses_what_does_not_fit(tmp_path, capsys):
    path = tmp_path / "memory.json"
    first, second = tmp_path / "day1.json", tmp_path / "day2.json"
    for out in (first, second):
        assert main(["simulate", *SIX_HOURS, "--planner", "harvest", "--runs", "2", "--knowledge", str(path),
                     "--json", str(out)]) == 0
    doc = json.loads(path.read_text())
    assert doc["missions"] == 2
    day1, day2 = (json.loads(p.read_text())[0] for p in (first, second))
    assert sum(doc["cells"]["events"]) == day1["events_collected"]["mean"] + day2["events_collected"]["mean"]
    assert day2["voi_total"] != day1["voi_total"]  # the second mission flew from what the first learned
    capsys.readouterr()
    (tmp_path / "corrupt.json").write_text('{"format": "uavmon-knowledge", "version": 1,')
    for argv, message in [
        (["--grid", "5", "--planner", "harvest", "--knowledge", str(path)], "was made for a 4x4 grid"),
        (["--planner", "mdp", "--knowledge", str(path)], "planner 'mdp' keeps no knowledge"),
        (["--planner", "harvest,tsp", "--knowledge", str(path)], "give exactly one --planner"),
        (["--planner", "harvest", "--knowledge", str(tmp_path / "corrupt.json")], "is not a knowledge file"),
    ]:
        assert main(["simulate", *SIX_HOURS, *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert json.loads(path.read_text())["missions"] == 2  # a refused command wrote nothing
