"""`uavmon simulate`: the JSON contract, determinism, plots, and one-line errors (exit 2)."""

import json
import os
import subprocess
import sys

import pytest
from sim_kit import REPO_ROOT

from uavmon.cli.main import main

QUICK = ["--dataset", "zebra:days=1", "--hours", "6", "--runs", "2"]


def uavmon(*args: str, cwd=REPO_ROOT) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "uavmon", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim")
    proc = uavmon("simulate", *QUICK, "--json", str(out / "a.json"), "--plots", str(out / "plots"))
    return proc, out


def test_json_contract_table_and_plots(quick_run):
    proc, out = quick_run
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    for planner in ("mdp", "greedy", "tsp", "random"):
        assert planner in proc.stdout
    results = json.loads((out / "a.json").read_text())
    assert [r["planner"] for r in results] == ["mdp", "greedy", "tsp", "random"]
    for r in results:
        assert r["runs"] == 2
        assert set(r["voi_total"]) >= {"mean", "std"} and r["voi_total"]["mean"] > 0
        assert len(r["voi_curve"]) == 6 and r["voi_curve"] == sorted(r["voi_curve"])
        assert r["voi_curve"][-1] == pytest.approx(r["voi_total"]["mean"])
        assert isinstance(r["events_generated"], int) and r["events_generated"] > 0
        assert 0 < r["events_collected"]["mean"] <= r["events_generated"]
        d = r["delay_minutes"]
        assert 0 <= d["q1"] <= d["median"] <= d["q3"] <= d["max"] and d["mean"] > 0
        assert set(r["encounters"]) >= {"mean", "std"}
        p = r["parameters"]
        for key in ("dataset", "hours", "seed", "runs", "epsilon", "gamma", "rows", "cols", "area_w_m",
                    "voi_b_per_min", "initial_reward", "r_negative", "observe_radius_m", "dt_stay_s",
                    "align_starts", "true_scale", "keep_aspect", "speed_mps", "round_s"):
            assert key in p, key
        used = (p["dataset"], p["hours"], p["seed"], p["epsilon"], p["dt_stay_s"])
        assert used == ("zebra:days=1", 6.0, 0, 0.2, 3600.0)
    for name in ("voi_over_time.png", "delay_boxplot.png", "encounters.png"):
        assert (out / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_seed_identical_json_other_seed_different(quick_run, tmp_path):
    _, out = quick_run
    again = uavmon("simulate", *QUICK, "--json", str(tmp_path / "b.json"))
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "b.json").read_bytes() == (out / "a.json").read_bytes()
    other = ["simulate", *QUICK, "--seed", "1", "--planner", "mdp", "--json", str(tmp_path / "c.json")]
    assert main(other) == 0
    mdp_seed0 = json.loads((out / "a.json").read_text())[0]
    mdp_seed1 = json.loads((tmp_path / "c.json").read_text())[0]
    assert mdp_seed1["voi_total"] != mdp_seed0["voi_total"]


def test_bad_option_is_one_line_exit_2_in_a_real_process(tmp_path):
    proc = uavmon("simulate", "--grid", "4y4", "--json", str(tmp_path / "x.json"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--grid" in lines[0] and "4y4" in lines[0]
    assert "Traceback" not in proc.stderr and not (tmp_path / "x.json").exists()


@pytest.mark.parametrize(("args", "words"), [
    (["--grid", "0"], ["--grid", "0"]),
    (["--grid", "60"], ["--grid", "60", "2500"]),
    (["--hours", "1e9"], ["--hours", "1e9"]),
    (["--epsilon", "1.5"], ["--epsilon", "1.5"]),
    (["--epsilon", "nan"], ["--epsilon", "nan"]),
    (["--gamma", "-0.1"], ["--gamma", "-0.1"]),
    (["--runs", "0"], ["--runs", "0"]),
    (["--runs", "two"], ["--runs", "two"]),
    (["--hours", "-3"], ["--hours", "-3"]),
    (["--hours", "abc"], ["--hours", "abc"]),
    (["--area-km", "0"], ["--area-km", "0"]),
    (["--area-km", "10x"], ["--area-km"]),
    (["--seed", "-1"], ["--seed", "-1"]),
    (["--dt-stay", "0"], ["--dt-stay", "0"]),
    (["--planner", "mdp,astar"], ["--planner", "astar"]),
    (["--dataset", "nosuchdata"], ["nosuchdata"]),
    (["--dataset", "missing.csv"], ["missing.csv"]),
])
def test_each_bad_option_names_itself(args, words, capsys, tmp_path):
    status = main(["simulate", *args, "--json", str(tmp_path / "x.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and all(w in err[0] for w in words), err
    assert not (tmp_path / "x.json").exists()


def test_output_paths_are_checked_before_running(tmp_path, capsys):
    assert main(["simulate", "--json", str(tmp_path)]) == 2
    (tmp_path / "file").write_text("x")
    assert main(["simulate", "--plots", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "--json" in err[0] and "--plots" in err[1]


def test_the_cruise_speed_is_an_option_and_slower_legs_take_more_rounds(tmp_path):
    """--speed: a real copter flies slower than the paper's 1 km per round; the legs between
    cells then take more whole rounds, and the run says which speed it used."""
    import json
    import subprocess
    import sys

    def run(speed: str) -> dict:
        out = tmp_path / f"s{speed}.json"
        subprocess.run([sys.executable, "-m", "uavmon", "simulate", "--area-km", "4", "--hours", "2",
                        "--planner", "tsp", "--runs", "1", "--speed", speed, "--json", str(out)],
                       check=True, capture_output=True)
        return json.loads(out.read_text())

    paper, slow = run("16.67")[0], run("5")[0]
    assert slow["parameters"]["speed_mps"] == 5.0
    assert paper["parameters"]["speed_mps"] == 16.67
    assert slow["visits"]["mean"] < paper["visits"]["mean"]  # each leg takes more rounds
