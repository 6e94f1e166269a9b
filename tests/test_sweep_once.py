"""A sweep flies a deterministic planner once per cell and files that run under every run."""

from __future__ import annotations

from sweep_kit import manifest

from uavmon.cli.main import build_parser, main
from uavmon.sweep.journal import read_journal
from uavmon.sweep.spec import build_spec
from uavmon.sweep.store import SweepStore

ARGS = ["--dataset", "zebra:days=1", "--hours", "6", "--param", "grid=2..3", "--planner", "mdp,tsp",
        "--runs", "3", "--no-progress"]


def test_only_run_0_of_a_deterministic_planner_is_flown_and_it_stands_for_all(tmp_path, capsys):
    args = build_parser().parse_args(["sweep", *ARGS, "--out", str(tmp_path / "unused")])
    spec = build_spec(args, args.scenario_defaults, ["mdp", "tsp"], 3)
    store = SweepStore(tmp_path / "unused", spec, "csv")
    todo = [(t.planner, t.run) for t in store.todo()]
    assert sorted(todo) == sorted([("mdp", 0), ("mdp", 1), ("mdp", 2), ("tsp", 0)] * 2)

    out = tmp_path / "sweep"
    assert main(["sweep", *ARGS, "--workers", "1", "--out", str(out)]) == 0
    assert "12 of 12 runs done" in capsys.readouterr().out
    records, _ = read_journal(out / "journal.jsonl")
    assert len(records) == 12 and manifest(out)["state"] == "complete"
    for cell in {r.cell for r in records}:
        tsp = [r for r in records if r.cell == cell and r.planner == "tsp"]
        assert sorted(r.run for r in tsp) == [0, 1, 2]
        assert len({(r.metrics.voi_total, r.metrics.events_collected) for r in tsp}) == 1
