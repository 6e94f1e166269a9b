"""`tools/memory_week.py --optimum`: each day's exact optimum is the best any flight of that
day collects, so neither the day's flight without memory nor the one with it beats it."""

from __future__ import annotations

import pytest

from tools.memory_week import share, week


@pytest.mark.parametrize("planner", ["harvest", "rendezvous"])
def test_no_day_of_the_week_beats_its_exact_optimum(tmp_path, planner):
    rows = week("zebra:days=8", False, 3, 6.0, 4.0, tmp_path, seed=1, optimum=True, planner_name=planner)
    assert [r["day"] for r in rows] == list(range(1, 8))
    assert rows[0]["with"] == rows[0]["without"]  # day 1 has nothing to remember
    assert any(r["with"] != r["without"] for r in rows[1:])  # the memory was read
    for r in rows:
        assert r["optimum"] is not None and r["optimum"] > 0
        assert max(r["with"], r["without"]) <= r["optimum"] * (1 + 1e-9)


def test_a_day_too_large_to_solve_shows_a_dash():
    assert share(10.0, None) == "—" and share(10.0, 40.0) == "0.25"
