"""The README's endurance table is rendered from the JSON `uavmon simulate` keeps."""

from __future__ import annotations

import json

from tools.endurance_table import PLAIN, VEHICLES, readme, stem


def _row(planner: str, voi: float, flights: int | None = None) -> dict:
    row = {"planner": planner, "voi_total": {"mean": voi, "std": 0.0},
           "collected_fraction": {"mean": 0.995}, "delay_minutes": {"median": 30.0}}
    if flights is not None:
        row |= {"flights": {"mean": flights}, "ground_hours": {"mean": 12.0}}
    return row


def test_one_row_per_planner_and_vehicle_with_the_share_of_unlimited(tmp_path):
    for name in ("buffalo", "zebra"):
        for vehicle in VEHICLES:
            limited = vehicle != "unlimited"
            rows = [_row("mdp", 100.0 if not limited else 80.0, 30 if limited else None),
                    _row("freshness", 200.0 if not limited else 150.0, 25 if limited else None)]
            (tmp_path / f"{stem(name, 10, vehicle)}.json").write_text(json.dumps(rows))
            if limited:
                plain = _row(PLAIN, 120.0, 33)
                (tmp_path / f"{stem(name, 10, vehicle)}.plain.json").write_text(json.dumps(plain))
    lines = readme(["buffalo", "zebra"], tmp_path).splitlines()
    assert lines[0] == "| planner | vehicle | buffalo | zebra |"
    assert len(lines) == 2 + 2 * 3 + 2  # two planners on three vehicles, the plain layer on two
    assert "| mdp | quad | 80 (0.80) · 99.5 % · 30 min · 30 · 12 h |" in lines[4]
    assert lines[-1].startswith(f"| *{PLAIN}* | quad | 120 (0.60) ·")
