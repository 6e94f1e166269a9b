"""`tools/daily_returns.py`: the recurrence shares of a hand-made week, worked out by hand."""

from __future__ import annotations

import subprocess
import sys

import pytest
from sim_kit import REPO_ROOT

from tools.daily_returns import active_hours, recurrence

H = 3600.0


def test_a_daily_visitor_shows_at_24_h_and_not_at_12_h():
    # Cell 0: an animal every day from 05:00 to 06:59 (two sightings an hour) for 4 days.
    # Cell 1: one always there. Cell 2: never anything.
    times = [d * 24 * H + h * H + m * 60.0 for d in range(4) for h in (5, 6) for m in (10, 40)]
    cells = [0] * len(times) + [1] * 96
    times += [k * H + 30 * 60.0 for k in range(96)]
    active = active_hours(cells, times, 3, 96)
    assert active.sum() == 4 * 2 + 96 and active[0, 5] and active[0, 6] and not active[0, 7]
    r = recurrence(active, quiet=3)
    assert r["base"] == pytest.approx((8 + 96) / (3 * 96))
    # after 1 h: cell 0's 8 active hours are followed by an active one 4 times (05:00 -> 06:00),
    # cell 1's 95 hours with a successor always
    assert r["after 1 h"] == pytest.approx((4 + 95) / (8 + 95))
    assert r["after 12 h"] == pytest.approx(84 / (8 + 84))  # cell 0 is never on 12 h after
    assert r["after 24 h"] == pytest.approx((6 + 72) / (6 + 72))
    # arrivals from hour 24 on: cell 0 at 05:00 on days 2-4, each after 3 quiet hours; quiet
    # cell-hours: cell 0's (those with no sighting in the 3 before) and all of cell 2's
    quiet_0 = sum(1 for h in range(24, 96) if not any(active[0, h - k] for k in (1, 2, 3)))
    assert r["arrival"] == pytest.approx(3 / (quiet_0 + 72))
    assert r["arrival after one 24 h before"] == 1.0  # every 05:00 of yesterday came back


def test_a_bad_option_is_one_line_and_status_2():
    for bad in (["--datasets", "gnu"], ["--grids", "4,x"], ["--quiet", "0"]):
        run = subprocess.run([sys.executable, "tools/daily_returns.py", *bad], cwd=REPO_ROOT,
                             capture_output=True, text=True, timeout=60)
        assert run.returncode == 2 and "Traceback" not in run.stderr
        assert run.stderr.strip().splitlines()[-1].startswith("daily_returns.py: error: ")
