"""A hover the planner holds is flown in one step (`HoversAhead`), and that changes nothing.

- `ClusterHeads.hover` hands over, round by round, exactly what one `handover` per round
  would (property test over random buffers and stretches);
- a planner that holds its hovers flies the same flight whether the simulator steps the
  held rounds one by one or in one go: the same visits, path and decision count, on a small
  network and on the real buffalo tracks, up to and past the horizon.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_kit import random_walk_tracks, small_params

from tools.shared_data import DATASETS
from uavmon.model.params import ModelParams
from uavmon.planners import make_planner
from uavmon.planners.base import HoversAhead, Planner, Visit, tell_mission_end
from uavmon.sim.batch import run_seed
from uavmon.sim.engine import FlightLog, fly
from uavmon.sim.heads import ClusterHeads
from uavmon.sim.scenario import prepare_scenario
from uavmon.traces import load_tracks


class RoundByRound:
    """The same planner without `take_hover`: the simulator asks it every round."""

    def __init__(self, inner: Planner) -> None:
        self.inner, self.name = inner, inner.name

    def reset(self, grid, start, rng) -> None:
        self.inner.reset(grid, start, rng)

    def set_mission_end(self, end_s: float) -> None:
        tell_mission_end(self.inner, end_s)

    def decide(self, cell: int, now_s: float) -> int:
        return self.inner.decide(cell, now_s)

    def learn(self, visit: Visit) -> None:
        self.inner.learn(visit)


def assert_same_flight(a: FlightLog, b: FlightLog) -> None:
    assert a.decisions == b.decisions
    assert len(a.visits) == len(b.visits)
    for x, y in zip(a.visits, b.visits, strict=True):
        assert (x.cell, x.arrival_s) == (y.cell, y.arrival_s)
        assert np.array_equal(x.event_times_s, y.event_times_s) and np.array_equal(x.event_irs, y.event_irs)
    assert np.array_equal(a.path_t_s, b.path_t_s) and np.array_equal(a.path_cells, b.path_cells)


@settings(max_examples=150, deadline=None)
@given(times=st.lists(st.integers(0, 400), max_size=30), taken=st.integers(0, 5),
       first=st.integers(0, 30), length=st.integers(0, 20), round_s=st.sampled_from([60.0, 7.0, 0.1]))
def test_a_held_hover_hands_over_what_one_handover_per_round_does(times, taken, first, length, round_s):
    sorted_t = np.sort(np.array(times, dtype=float)) * round_s / 10.0  # several a round, some on its end
    shared = SimpleNamespace(cell_buffers=[(sorted_t.tolist(), sorted_t, np.arange(len(sorted_t)) + 1.0)])
    one, per_round = ClusterHeads(shared), ClusterHeads(shared)  # what `Scenario.cell_buffers` holds
    before = min(taken, first) * round_s  # an earlier visit may have taken some
    one.handover(0, before)
    per_round.handover(0, before)
    block = one.hover(0, first, first + length, round_s)
    expected = [per_round.handover(0, r * round_s) for r in range(first, first + length + 1)]
    assert [(v.cell, v.arrival_s) for v in block] == [(v.cell, v.arrival_s) for v in expected]
    for got, want in zip(block, expected, strict=True):
        assert np.array_equal(got.event_times_s, want.event_times_s)
        assert np.array_equal(got.event_irs, want.event_irs)
        assert got.event_times_s.base is None and not got.event_times_s.flags.writeable
    assert one.pending() == per_round.pending()


@pytest.mark.parametrize("hours", [10.0, 10.25])
def test_harvest_flies_the_same_flight_held_or_round_by_round(hours):
    params = small_params(side_km=6.0, n=3, dt_stay_s=1200.0)
    tracks = random_walk_tracks(np.random.default_rng(5), n_animals=5, hours=hours, side_m=6000.0)
    sc = prepare_scenario(tracks, params, hours=hours)
    planner = make_planner("harvest", params)
    assert isinstance(planner, HoversAhead)
    held = fly(sc, planner, run_seed(0, 0))
    assert held.decisions > len({v.arrival_s for v in held.visits if v.n_events})  # it did hold hovers
    assert_same_flight(held, fly(sc, RoundByRound(make_planner("harvest", params)), run_seed(0, 0)))


@pytest.mark.parametrize("name", ["harvest", "rendezvous"])
def test_on_real_tracks_the_held_flight_is_the_same(name):
    """`rendezvous` holds its own hovers too (waiting for a sighting due): the same flight."""
    params = ModelParams().with_(rows=4, cols=4)
    tracks = load_tracks(DATASETS / "buffalo.csv", area_w_m=params.area_w_m, area_h_m=params.area_h_m,
                         align_starts=True)
    sc = prepare_scenario(tracks, params, hours=120.0)
    planner = make_planner(name, params)
    held = fly(sc, planner, run_seed(0, 0))
    if name == "rendezvous":
        assert planner.overrides > 0 and planner.own_hovers_held > 0  # it did hold a wait of its own
    assert_same_flight(held, fly(sc, RoundByRound(make_planner(name, params)), run_seed(0, 0)))


class Camper:
    """Two hovers, each held `hold` rounds more, then a move to the next cell, and again."""

    name = "camper"

    def __init__(self, hold: int) -> None:
        self.hold, self._pending = hold, 0

    def reset(self, grid, start, rng) -> None:
        self.n, self._pending, self._step = grid.n_cells, 0, 0

    def decide(self, cell: int, now_s: float) -> int:
        if self._pending:
            self._pending -= 1
            return cell
        self._step += 1
        if self._step % 3:  # two hovers, then a move
            self._pending = self.hold
            return cell
        return (cell + 1) % self.n

    def learn(self, visit: Visit) -> None:
        pass


class HeldCamper(Camper):
    """The same, telling the simulator of its held rounds."""

    def take_hover(self) -> int:
        ahead, self._pending = self._pending, 0
        return ahead


@pytest.mark.parametrize("hold", [1, 4, 9])
@pytest.mark.parametrize("hours", [2.0, 2.05, 2.1, 2.15, 2.2])
def test_a_held_hover_cut_by_the_horizon_ends_the_flight_as_round_by_round(hold, hours):
    params = small_params(side_km=6.0, n=3, dt_stay_s=600.0)
    tracks = random_walk_tracks(np.random.default_rng(2), n_animals=4, hours=hours, side_m=6000.0)
    sc = prepare_scenario(tracks, params, hours=hours)
    assert isinstance(HeldCamper(hold), HoversAhead) and not isinstance(Camper(hold), HoversAhead)
    assert_same_flight(fly(sc, HeldCamper(hold), run_seed(0, 0)), fly(sc, Camper(hold), run_seed(0, 0)))
