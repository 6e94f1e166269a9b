"""The planner seam cannot leak: a planner learns of an event only when a visit hands it over.

Every registered planner is flown inside a recorder that forwards each call and keeps what
was passed. Then, against the scenario's own event table:
- every event a visit delivered had happened by that visit and was in the visited cell;
- each event was delivered once, and the arrays delivered hold nothing else (no view into
  the cluster heads' buffers, whose `.base` would reveal events not yet collected);
- nothing but the grid's geometry, the start cell, a Generator, the decision times and the
  mission end reaches the planner.
"""

from __future__ import annotations

import numpy as np
import pytest
from sim_kit import random_walk_tracks, small_params

from uavmon.model.grid import Grid
from uavmon.planners import make_planner, planner_names
from uavmon.planners.base import Planner, Visit, tell_mission_end
from uavmon.sim.batch import run_seed
from uavmon.sim.engine import fly
from uavmon.sim.scenario import prepare_scenario


class Recorder:
    """Forwards every call to a real planner and records its arguments."""

    def __init__(self, inner: Planner) -> None:
        self.inner = inner
        self.name = inner.name
        self.calls: list[tuple[str, tuple]] = []

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self.calls.append(("reset", (grid, start, rng)))
        self.inner.reset(grid, start, rng)

    def set_mission_end(self, end_s: float) -> None:
        self.calls.append(("set_mission_end", (end_s,)))
        tell_mission_end(self.inner, end_s)

    def decide(self, cell: int, now_s: float) -> int:
        self.calls.append(("decide", (cell, now_s)))
        return self.inner.decide(cell, now_s)

    def learn(self, visit: Visit) -> None:
        self.calls.append(("learn", (visit,)))
        self.inner.learn(visit)


@pytest.fixture(scope="module")
def scenario():
    # 3 x 3 cells of 2 km (legs of 2-3 rounds), 5 animals wandering for 10 h, an event
    # every 20 min of a stay: hundreds of events in every cell the animals use.
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    tracks = random_walk_tracks(np.random.default_rng(11), n_animals=5, hours=10.0, side_m=6000.0)
    return prepare_scenario(tracks, params, hours=10.0)


@pytest.mark.parametrize("name", planner_names())
def test_a_planner_sees_only_what_visits_handed_over(scenario, name):
    recorder = Recorder(make_planner(name, scenario.params))
    log = fly(scenario, recorder, run_seed(0, 0))
    kinds = [kind for kind, _ in recorder.calls]
    assert kinds[:3] == ["reset", "set_mission_end", "learn"]
    assert set(kinds) == {"reset", "set_mission_end", "decide", "learn"}

    grid, start, rng = recorder.calls[0][1]
    assert grid == Grid(3, 3, 6000.0, 6000.0) and type(grid) is Grid  # geometry, nothing else
    assert start == 0 and isinstance(rng, np.random.Generator)
    assert recorder.calls[1][1] == (scenario.horizon_s,)

    visits = [args[0] for kind, args in recorder.calls if kind == "learn"]
    assert visits == log.visits
    assert Visit._fields == ("cell", "arrival_s", "event_times_s", "event_irs")
    ev = scenario.events
    delivered: list[tuple[float, int]] = []
    for v in visits:
        assert type(v) is Visit and type(v.cell) is int and type(v.arrival_s) is float
        for arr in (v.event_times_s, v.event_irs):
            assert arr.base is None and arr.shape == (v.n_events,)  # owns exactly what it shows
            assert not arr.flags.writeable
        assert np.all(v.event_times_s <= v.arrival_s)  # happened before the visit delivered it
        delivered += [(float(t), v.cell) for t in v.event_times_s]
    assert sum(v.n_events for v in visits) > 100
    # Exactly the table's events of each cell up to its last visit, each once: so every
    # delivered event is real, was in the visited cell, and none came twice.
    last_visit = {v.cell: v.arrival_s for v in visits}
    due = sorted((t, c) for t, c in zip(ev.t_s.tolist(), ev.cell.tolist(), strict=True)
                 if c in last_visit and t <= last_visit[c])
    assert sorted(delivered) == due

    # Decisions are asked at the instants of the visits, and only of cells the UAV is in.
    decisions = [args for kind, args in recorder.calls if kind == "decide"]
    for (cell, now), v in zip(decisions, visits, strict=False):
        assert (cell, now) == (v.cell, v.arrival_s)


def test_visit_arrays_cannot_be_written_by_a_planner(scenario):
    recorder = Recorder(make_planner("random", scenario.params))
    log = fly(scenario, recorder, run_seed(0, 1))
    some = next(v for v in log.visits if v.n_events)
    with pytest.raises(ValueError):
        some.event_times_s[0] = 0.0
