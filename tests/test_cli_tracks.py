"""`uavmon tracks` as a user runs it: summary, JSON, export, and one-line errors."""

import json
import os
import subprocess
import sys
from pathlib import Path

from tools.shared_data import DATASETS
from uavmon.traces import load_raw, read_movebank

REPO_ROOT = Path(__file__).resolve().parents[1]


def uavmon(*args, cwd=REPO_ROOT):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=60)


def test_summary_table_of_a_real_file():
    result = uavmon("tracks", str(DATASETS / "buffalo.csv"))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[1].split()[:3] == ["animal", "fixes", "first"]
    assert [line.split()[0] for line in lines[2:8]] == ["Cilla", "Gabs", "Mvubu", "Pepper", "Queen", "Toni"]
    assert "steps per fix: median 152 m" in result.stdout
    assert lines[-1] == "skipped rows: none"


def test_json_and_export_of_built_in_data(tmp_path):
    out = tmp_path / "zebra.csv"
    result = uavmon("tracks", "zebra:animals=2,days=1", "--json", "--export", str(out), "--seed", "4")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert [a["name"] for a in summary["animals"]] == ["zebra-01", "zebra-02"]
    assert summary["animals"][0]["steps"]["fixes"] == 144
    assert summary["animals"][0]["first_utc"] == "2005-06-01 00:00"
    assert set(summary["total"]) >= {"step_median_m", "step_p90_m", "within_1km_1h_share"}
    assert result.stderr.strip() == f"wrote 288 fixes of 2 animals to {out}"
    back, original = read_movebank(out), load_raw("zebra:animals=2,days=1", seed=4)
    assert back.names == original.names and (back.lat_deg == original.lat_deg).all()


def test_bad_file_is_one_line_and_exit_status_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("timestamp,location-long,location-lat,individual-local-identifier\n"
                   "2005-07-14 05:35:00,31.5,-24.5,A\n"
                   "2005-07-14 06:35:00,31.5,-124.5,A\n")
    result = uavmon("tracks", "bad.csv", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr == ("uavmon: error: bad.csv:3: column 'location-lat': "
                             "latitude -124.5 is outside [-90, 90]\n")


def test_unknown_dataset_and_failed_export(tmp_path):
    result = uavmon("tracks", "zebras")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.startswith("uavmon: error: unknown dataset 'zebras'")
    (tmp_path / "notes.txt").write_text("a file, not a folder")
    result = uavmon("tracks", "tortoise:days=1", "--export", str(tmp_path / "notes.txt" / "t.csv"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    target = tmp_path / "notes.txt" / "t.csv"
    assert result.stderr.startswith(f"uavmon: error: --export: cannot write '{target}'")
    assert len(result.stderr.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
