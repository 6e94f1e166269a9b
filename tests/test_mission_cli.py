"""`uavmon export`, `uavmon mission show` and `uavmon mission convert` as a user runs them:
real files, exit statuses, one-line errors, nothing written on failure, and the example
missions in missions/ byte-for-byte what tools/make_missions.py makes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from mission_samples import REPO_ROOT, run_uavmon, sample_mission

from uavmon.mission.files import read_mission, write_mission
from uavmon.mission.qgc_plan import format_plan
from uavmon.mission.waypoints import format_waypoints

pytestmark = pytest.mark.timeout(120)


def test_export_tsp_writes_a_checked_mission(tmp_path):
    out = tmp_path / "tour.plan"
    done = run_uavmon("export", "--planner", "tsp", "--grid", "4", "--origin", "0.2930,36.8990",
                      "--alt", "90", "--hold", "45", "--accept-radius", "15", "--cycles", "2",
                      "--firmware", "px4", "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "tsp: 2 cycle(s) of a 16-cell tour" in done.stdout
    mission = read_mission(out)
    waypoints = [i for i in mission.items if i.command == 16]
    assert len(waypoints) == 33 and {w.z for w in waypoints} == {90.0} and mission.firmware == "px4"
    assert {(w.param1, w.param2) for w in waypoints} == {(45.0, 15.0)}
    assert mission.items[-1].command == 20


@pytest.mark.parametrize("fmt", ["waypoints", "geojson", "kml"])
@pytest.mark.slow
def test_export_format_option_and_loiter_end(tmp_path, fmt):
    out = tmp_path / "tour.out"
    done = run_uavmon("export", "--planner", "random", "--steps", "5", "--seed", "3", "--end", "loiter",
                      "--format", fmt, "-o", str(out))
    assert done.returncode == 0, done.stderr
    mission = read_mission(out, fmt)
    assert mission.items[-1].command == 17 and mission.items[0].command == 22


def test_export_mdp_trains_then_rolls_out(tmp_path):
    out = tmp_path / "mdp.waypoints"
    done = run_uavmon("export", "--planner", "mdp", "--train", "zebra", "--hours", "24", "--steps", "10",
                      "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "mdp: trained on zebra (24 h), greedy (ε = 0) rollout of 10 decisions" in done.stdout
    assert read_mission(out).items[0].command == 22


@pytest.mark.parametrize(("args", "message"), [
    (["--planner", "mdp"], "--planner mdp: it learns from visits, so it must be trained before export"),
    (["--planner", "tsp", "--train", "zebra"], "--train: planner tsp learns nothing from visits"),
    (["--planner", "tsp", "--alt", "150"], "item 0 (NAV_TAKEOFF): altitude 150 m above home is outside"),
    (["--planner", "tsp", "--cycles", "50"], "the mission has 804 items, more than the limit of 649"),
    (["--planner", "dijkstra"], "--planner: unknown planner 'dijkstra'"),
    (["--planner", "tsp", "--origin", "95,36"], "--origin: latitude 95 is outside [-90, 90]"),
    (["--planner", "random", "--cycles", "2"], "--cycles: random does not fly a repeating tour"),
])
@pytest.mark.slow
def test_export_refuses_bad_requests_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "x.plan"
    done = run_uavmon("export", *args, "-o", str(out))
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr and "Traceback" not in done.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_show_lists_items_and_summary(tmp_path):
    path = tmp_path / "tour.waypoints"
    write_mission(path, sample_mission())
    done = run_uavmon("mission", "show", str(path))
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].endswith("(waypoints): valid")
    assert lines[1].split() == ["seq", "command", "frame", "lat", "lon", "alt", "hold", "s", "radius", "m"]
    assert lines[2].split()[:2] == ["0", "NAV_TAKEOFF"]
    assert any(line.startswith("20 items (17 waypoints); path 450.00 km") for line in lines)
    assert any("1745.0 m AMSL" in line for line in lines)
    as_json = json.loads(run_uavmon("mission", "show", "--json", str(path)).stdout)
    assert len(as_json["items"]) == 20 and as_json["summary"]["waypoints"] == 17


def _malformed_files() -> dict[str, str]:
    waypoints = format_waypoints(sample_mission()).split("\n")
    plan = format_plan(sample_mission())

    def wp_field(line: int, field: int, value: str) -> str:
        lines = list(waypoints)
        parts = lines[line].split("\t")
        parts[field] = value
        lines[line] = "\t".join(parts)
        return "\n".join(lines)

    lat = f"{sample_mission().items[3].lat_deg:.7f}".rstrip("0")
    return {
        "header.waypoints": "\n".join(["QGC WPL 999", *waypoints[1:]]),
        "fields11.waypoints": "\n".join([*waypoints[:3], "\t".join(waypoints[3].split("\t")[:11]),
                                         *waypoints[4:]]),
        "nonnumeric.waypoints": wp_field(4, 8, "0.5N"),
        "seqgap.waypoints": wp_field(4, 0, "7"),
        "lat95.waypoints": wp_field(4, 8, "95.00000000"),
        "syntax.plan": plan.replace('"command": 16,', '"command": 16', 1),
        "lat95.plan": plan.replace(f"{lat},", "95.0,", 1),
        "missing.plan": plan.replace('"plannedHomePosition"', '"plannedHome"', 1),
        "type.plan": plan.replace('"frame": 6', '"frame": "six"', 1),
    }


EXPECTED_LINE = {"header.waypoints": 1, "fields11.waypoints": 4, "nonnumeric.waypoints": 5,
                 "seqgap.waypoints": 5, "lat95.waypoints": 5}


@pytest.mark.parametrize("name", list(_malformed_files()))
@pytest.mark.slow
def test_malformed_files_fail_every_reader_with_the_line(tmp_path, name):
    path = tmp_path / name
    path.write_text(_malformed_files()[name])
    before = set(tmp_path.iterdir())
    existing = tmp_path / "existing.kml"
    existing.write_text("keep me")
    for command in (["mission", "show", str(path)],
                    ["mission", "convert", str(path), str(tmp_path / "out.geojson")],
                    ["mission", "convert", str(path), str(existing)]):
        done = run_uavmon(*command)
        assert done.returncode == 2, (command, done.stdout, done.stderr)
        error = done.stderr.strip()
        assert "\n" not in error and "Traceback" not in error
        prefix = f"uavmon: error: {path}:"
        assert error.startswith(prefix)
        line = error[len(prefix):].split(":")[0]
        assert line.isdigit()
        if name in EXPECTED_LINE:
            assert int(line) == EXPECTED_LINE[name]
    assert set(tmp_path.iterdir()) == before | {existing}  # nothing written, nothing half-written
    assert existing.read_text() == "keep me"


def test_convert_says_what_the_target_drops(tmp_path):
    source = tmp_path / "tour.plan"
    write_mission(source, sample_mission())
    done = run_uavmon("mission", "convert", str(source), str(tmp_path / "tour.waypoints"))
    assert done.returncode == 0, done.stderr
    assert "note: waypoints cannot carry the geofence polygon, the cruise/hover speeds, the firmware type" \
        in done.stdout
    back = run_uavmon("mission", "convert", str(tmp_path / "tour.waypoints"), str(tmp_path / "back.plan"))
    assert "speeds taken from the DO_CHANGE_SPEED item (16.7 m/s)" in back.stdout
    assert "no firmware: the plan says firmwareType 0 (generic)" in back.stdout
    assert read_mission(tmp_path / "back.plan").items == sample_mission().items


@pytest.mark.slow
def test_example_missions_are_up_to_date(tmp_path):
    done = subprocess.run([sys.executable, "tools/make_missions.py", "--out", str(tmp_path)], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(REPO_ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    committed = REPO_ROOT / "missions"
    fresh = sorted(p.name for p in tmp_path.iterdir())
    assert fresh == sorted(p.name for p in committed.iterdir())
    for name in fresh:
        assert (tmp_path / name).read_bytes() == (committed / name).read_bytes(), \
            f"missions/{name} is stale: run python tools/make_missions.py"
    for name in fresh:
        if name != "README.md":
            assert run_uavmon("mission", "show", str(committed / name)).returncode == 0
