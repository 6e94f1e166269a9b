"""`uavmon sweep` on local processes: tables, simulate-identical cells, resume, failures, Ctrl-C,
and one-line errors with their exit codes."""

import contextlib
import json
import os
import shutil
import signal
import statistics
import time
from pathlib import Path

import pytest
from sweep_kit import (
    SMALL,
    SMALL_HOURS,
    SMALL_RUNS,
    cell_of,
    manifest,
    outputs,
    small_sweep_dir,
    start_uavmon,
    uavmon,
)

from uavmon.cli.main import main
from uavmon.sweep.tables import CURVE_COLUMNS, PARAM_COLUMNS, RUN_COLUMNS, read_table


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    return small_sweep_dir(tmp_path_factory)


def test_one_row_per_run_every_parameter_and_metric_a_column(small):
    runs = read_table(small / "runs.csv", RUN_COLUMNS)
    header = (small / "runs.csv").read_text().splitlines()[0].split(",")
    assert header == [name for name, _ in RUN_COLUMNS]
    assert len(runs["cell"]) == SMALL_RUNS
    keys = list(zip(runs["epsilon"], runs["grid"], runs["planner"], runs["run"], strict=True))
    assert keys == [(e, g, p, k) for e in (0.0, 0.5) for g in ("2x2", "3x3") for p in ("mdp", "tsp")
                    for k in (0, 1)]  # the specification's order, whichever run finished first
    assert set(runs["dataset"]) == {"zebra:days=1"} and set(runs["hours"]) == {6.0}
    assert set(runs["rows"]) == {2, 3} and set(runs["gamma"]) == {0.9}
    assert set(runs["align_starts"]) == {False}
    for i in range(SMALL_RUNS):
        assert 0 < runs["events_collected"][i] <= runs["events_generated"][i]
        assert runs["delay_q1_min"][i] <= runs["delay_median_min"][i] <= runs["delay_q3_min"][i]
    curves = read_table(small / "voi_curve.csv", CURVE_COLUMNS)
    assert len(curves["cell"]) == SMALL_RUNS * SMALL_HOURS
    for i in range(SMALL_RUNS):
        values = curves["voi_cumulative"][i * SMALL_HOURS:(i + 1) * SMALL_HOURS]
        assert curves["hour"][i * SMALL_HOURS:(i + 1) * SMALL_HOURS] == list(range(1, SMALL_HOURS + 1))
        assert values == sorted(values) and values[-1] == pytest.approx(runs["voi_total"][i])
    m = manifest(small)
    assert (m["state"], m["runs_done"], m["runs_total"], m["runs_failed"]) == ("complete", 16, 16, 0)
    assert m["spec"]["params"] == {"epsilon": {"text": "0:0.5:0.5", "values": ["0", "0.5"]},
                                   "grid": {"text": "2..3", "values": ["2", "3"]}}
    assert m["spec"]["planners"] == ["mdp", "tsp"] and m["spec"]["runs"] == 2
    assert {"uavmon", "python", "numpy", "distributed"} <= set(m["versions"])
    assert len(list((small / "cells").glob("*.json"))) == 4


def test_a_cell_is_exactly_what_simulate_writes(small, tmp_path):
    sim = tmp_path / "sim.json"
    assert main(["simulate", "--dataset", "zebra:days=1", "--hours", "6", "--epsilon", "0.5", "--grid", "3",
                 "--planner", "mdp,tsp", "--runs", "2", "--json", str(sim)]) == 0
    cell = cell_of(small, epsilon="0.5", grid="3")
    assert (small / "cells" / f"{cell}.json").read_bytes() == sim.read_bytes()
    runs = read_table(small / "runs.csv", RUN_COLUMNS)
    mine = [v for c, v in zip(runs["cell"], runs["voi_total"], strict=True) if c == cell]
    assert mine == [r["voi_total"] for p in json.loads(sim.read_text()) for r in p["per_run"]]


def test_resume_after_a_torn_journal_runs_only_what_is_missing(small, tmp_path, capsys):
    out = tmp_path / "sweep"
    shutil.copytree(small, out)
    lines = (out / "journal.jsonl").read_text().splitlines(keepends=True)
    (out / "journal.jsonl").write_text("".join(lines[:5]) + lines[5][:100])  # killed while writing line 6
    for name in ("runs.csv", "voi_curve.csv"):
        (out / name).unlink()
    for path in (out / "cells").iterdir():
        path.unlink()
    assert main(["sweep", *SMALL, "--workers", "1", "--out", str(out), "--resume"]) == 0
    assert "16 of 16 runs done (11 now, 5 already in" in capsys.readouterr().out
    assert outputs(out) == outputs(small)
    assert len((out / "journal.jsonl").read_text().splitlines()) == SMALL_RUNS


def test_resume_with_more_runs_adds_only_the_new_seeds(small, tmp_path, capsys):
    out = tmp_path / "sweep"
    shutil.copytree(small, out)
    more = [a if a != "2" or SMALL[i - 1] != "--runs" else "3" for i, a in enumerate(SMALL)]
    assert main(["sweep", *more, "--workers", "1", "--out", str(out), "--resume"]) == 0
    assert "24 of 24 runs done (8 now, 16 already in" in capsys.readouterr().out
    old, new = read_table(small / "runs.csv", RUN_COLUMNS), read_table(out / "runs.csv", RUN_COLUMNS)
    kept = [i for i, k in enumerate(new["run"]) if k < 2]
    assert [new["voi_total"][i] for i in kept] == old["voi_total"]


@pytest.mark.slow
def test_failing_runs_are_reported_with_their_parameters_and_others_are_kept(tmp_path, capsys):
    bad = tmp_path / "herd.csv"
    good_rows = ("2020-01-01 00:00:00,31.0,-24.0,a\n2020-01-01 01:00:00,31.02,-24.01,a\n"
                 "2020-01-01 02:00:00,31.04,-24.0,a\n")
    header = "timestamp,location-long,location-lat,individual-local-identifier\n"
    bad.write_text(header + good_rows + "yesterday,31.0,-24.0,a\n")
    out = tmp_path / "sweep"
    args = ["sweep", "--dataset", "zebra:days=1", "--dataset", str(bad), "--hours", "3",
            "--param", "grid=2,3", "--runs", "2", "--workers", "2", "--no-progress", "--out", str(out)]
    assert main(args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    failed = [line for line in err if "run failed" in line]
    assert len(failed) == 4 and "Traceback" not in "".join(err)
    assert all(f"dataset={bad}" in line and "herd.csv:5" in line and "yesterday" in line for line in failed)
    assert any("grid=3 planner=mdp run=1" in line for line in failed)
    assert "4 of 8 runs failed" in err[-1] and "failures.csv" in err[-1]
    runs = read_table(out / "runs.csv", RUN_COLUMNS)
    assert set(runs["dataset"]) == {"zebra:days=1"} and len(runs["cell"]) == 4
    failures = (out / "failures.csv").read_text().splitlines()
    assert len(failures) == 5 and failures[0] == "cell,planner,run,parameters,error"
    m = manifest(out)
    assert (m["state"], m["runs_done"], m["runs_failed"]) == ("failed", 4, 4)
    assert len(list((out / "cells").glob("*.json"))) == 2

    bad.write_text(header + good_rows)  # fixed: --resume runs the failed runs again, only them
    assert main([*args, "--resume"]) == 0
    assert "8 of 8 runs done (4 now, 4 already in" in capsys.readouterr().out
    assert not (out / "failures.csv").exists() and manifest(out)["state"] == "complete"


@pytest.mark.slow
def test_ctrl_c_keeps_what_finished_and_resume_completes_it(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", "--dataset", "tortoise", "--param", "grid=2..8", "--runs", "30", "--workers", "1",
            "--no-progress", "--out", str(out)]
    proc = start_uavmon(*args, start_new_session=True)
    deadline = time.monotonic() + 60
    journal = out / "journal.jsonl"
    while not (journal.exists() and journal.read_text().count("\n") >= 3):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err
    kept = read_table(out / "runs.csv", RUN_COLUMNS)
    m = manifest(out)
    assert m["state"] == "interrupted" and 3 <= m["runs_done"] == len(kept["cell"]) < 210
    assert len(read_table(out / "voi_curve.csv", CURVE_COLUMNS)["cell"]) == 200 * len(kept["cell"])

    again = uavmon(*args, "--resume")
    assert again.returncode == 0, again.stderr
    assert f"210 of 210 runs done ({210 - m['runs_done']} now, {m['runs_done']} already" in again.stdout
    sim = tmp_path / "sim.json"
    assert main(["simulate", "--dataset", "tortoise", "--grid", "8", "--planner", "mdp", "--runs", "30",
                 "--json", str(sim)]) == 0
    assert (out / "cells" / f"{cell_of(out, grid='8')}.json").read_bytes() == sim.read_bytes()


@pytest.mark.parametrize(("args", "words"), [
    (["--param", "epsilon=0:2:0.5"], ["--param epsilon=0:2:0.5", "--epsilon", "'1.5'"]),
    (["--param", "grid=0..2"], ["--param grid=0..2", "'0'"]),
    (["--param", "grid=60"], ["--param grid=60", "2500"]),
    (["--param", "grid=2", "--param", "grid=3"], ["grid", "swept twice"]),
    (["--param", "epsilon=0.1,0.3", "--epsilon", "0.3"], ["--param epsilon=0.1,0.3", "--epsilon is also"]),
    (["--param", "align-starts=true,false", "--align-starts"], ["--align-starts is also given"]),
    (["--param", "hours=5", "--hours", "3"], ["--hours is also given"]),
    (["--param", "speed=3"], ["unknown parameter", "'speed'"]),
    (["--param", "planner=mdp"], ["--planner"]),
    (["--area-km", "10x"], ["--area-km", "10x"]),
    (["--dataset", "zebra@grid"], ["--dataset zebra@grid", "needs a value"]),
    (["--dataset", "zebra@speed=3"], ["--dataset zebra@speed=3", "unknown parameter"]),
    (["--dataset", "zebra@epsilon=0.1", "--param", "epsilon=0.2,0.3"], ["epsilon is also swept"]),
    (["--dataset", "zebra", "--dataset", "zebra"], ["same scenario"]),
    (["--dataset", "nosuch.csv"], ["nosuch.csv", "no such file"]),
    (["--runs", "0"], ["--runs", "0"]),
    (["--workers", "0"], ["--workers", "0"]),
    (["--planner", "astar"], ["--planner", "astar"]),
    (["--executor", "ray://127.0.0.1:1"], ["--executor", "ray://"]),
    (["--executor", "dask://127.0.0.1"], ["--executor", "dask://HOST:PORT"]),
    (["--executor", "dask://127.0.0.1:99999"], ["--executor", "99999"]),
    (["--dask-timeout", "0"], ["--dask-timeout", "0"]),
])
def test_bad_options_are_one_line_exit_2_and_write_nothing(args, words, tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(w in err[0] for w in words), err
    assert not out.exists()


def test_output_directory_rules(small, tmp_path, capsys):
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["sweep", *SMALL, "--out", str(busy)]) == 2
    assert main(["sweep", *SMALL, "--out", str(afile)]) == 2
    assert main(["sweep", *SMALL, "--out", str(tmp_path / "empty"), "--resume"]) == 2
    assert main(["sweep", *SMALL, "--out", str(small)]) == 2
    assert main(["sweep", *SMALL, "--out", str(small), "--resume", "--format", "parquet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 5
    assert "other files" in err[0] and "--resume" in err[0]
    assert "not a directory" in err[1]
    assert "holds no sweep" in err[2]
    assert "already holds a sweep" in err[3]
    assert "--format parquet" in err[4] and "csv" in err[4]
    assert [p.name for p in busy.iterdir()] == ["notes.txt"] and (busy / "notes.txt").read_text() == "mine"


def test_parquet_tables_hold_the_same_values(small, tmp_path):
    out = tmp_path / "sweep"
    assert main(["sweep", *SMALL, "--workers", "1", "--format", "parquet", "--out", str(out)]) == 0
    assert read_table(out / "runs.parquet", RUN_COLUMNS) == read_table(small / "runs.csv", RUN_COLUMNS)
    assert read_table(out / "voi_curve.parquet", CURVE_COLUMNS) == read_table(small / "voi_curve.csv",
                                                                              CURVE_COLUMNS)
    import pyarrow.parquet as pq

    schema = pq.read_schema(out / "runs.parquet")
    assert str(schema.field("epsilon").type) == "double" and str(schema.field("align_starts").type) == "bool"
    assert [name for name, _ in PARAM_COLUMNS] == schema.names[3:3 + len(PARAM_COLUMNS)]


def _worker_pids(parent: int) -> list[int]:
    """The sweep's worker processes: its children started by multiprocessing's spawn."""
    pids = []
    for pid in Path(f"/proc/{parent}/task/{parent}/children").read_text().split():
        with contextlib.suppress(FileNotFoundError):
            if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes():
                pids.append(int(pid))
    return pids


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc to find the workers")
@pytest.mark.slow
def test_a_killed_worker_fails_only_its_runs(tmp_path):
    out = tmp_path / "sweep"
    args = ["sweep", "--dataset", "tortoise", "--param", "grid=2..8", "--runs", "30", "--workers", "2",
            "--no-progress", "--out", str(out)]
    proc = start_uavmon(*args)
    journal = out / "journal.jsonl"
    deadline = time.monotonic() + 60
    while not (journal.exists() and journal.read_text().count("\n") >= 3
               and len(_worker_pids(proc.pid)) == 2):
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    os.kill(_worker_pids(proc.pid)[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    m = manifest(out)
    assert 1 <= m["runs_failed"] <= 2 and m["runs_done"] == 210 - m["runs_failed"], (err, m["state"])
    assert all("worker process died" in f["error"] for f in m["failures"])
    assert "Traceback" not in err and "worker process died" in err
    again = uavmon(*args, "--resume")
    assert again.returncode == 0 and f"({m['runs_failed']} now, {m['runs_done']} already" in again.stdout


def test_the_sweep_markdown_tool_tabulates_each_cells_voi_and_bolds_the_best(small):
    from tools.sweep_markdown import markdown, read_voi

    runs = read_table(small / "runs.csv", RUN_COLUMNS)
    [dataset] = set(runs["dataset"])
    rows = list(zip(runs["grid"], runs["epsilon"], runs["voi_total"], strict=True))

    def cell(grid: str, epsilon: float) -> tuple[float, str]:
        voi = [v for g, e, v in rows if (g, e) == (grid, epsilon)]
        assert len(voi) >= 2
        return statistics.fmean(voi), f"{statistics.fmean(voi):.0f} ± {statistics.stdev(voi):.0f}"

    def row(cells: list[tuple[float, str]]) -> str:
        best = max(mean for mean, _ in cells)
        return " | ".join(f"**{text}**" if mean == best else text for mean, text in cells)

    text = markdown(read_voi(small / "runs.csv"), grid_at="2x2", epsilon_at=0.5)
    eps_table, grid_table = text.split("\n\n")
    assert eps_table.splitlines() == ["| ε at 2×2 | 0 | 0.5 |", "|---|---:|---:|",
                                      f"| {dataset} | {row([cell('2x2', 0.0), cell('2x2', 0.5)])} |"]
    assert grid_table.splitlines() == ["| grid at ε = 0.5 | 2×2 | 3×3 |", "|---|---:|---:|",
                                       f"| {dataset} | {row([cell('2x2', 0.5), cell('3x3', 0.5)])} |"]
