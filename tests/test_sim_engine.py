"""The simulator on hand-made tracks, with VoI, delays and encounters worked out by hand.

The network is 2 km x 2 km in 2 x 2 cells of 1 km; at 1 km/round a side leg takes one
round, a diagonal (1.41 km) two. Cells: 0 NW (-500, 500), 1 NE, 2 SW, 3 SE (500, -500).
"""

import math

import numpy as np
import pytest
from sim_kit import scenario

from uavmon.model.grid import Grid
from uavmon.planners.base import Visit
from uavmon.planners.tsp import TspPlanner
from uavmon.sim.batch import run_once, run_planner, run_seed
from uavmon.sim.engine import fly
from uavmon.sim.metrics import flight_metrics


class Scripted:
    """A user planner that flies a fixed list of cells, then hovers (plugs in like any other)."""

    name = "scripted"

    def __init__(self, cells: list[int]) -> None:
        self.cells = cells
        self.learned: list[Visit] = []

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self.queue = list(self.cells)

    def decide(self, cell: int, now_s: float) -> int:
        return self.queue.pop(0) if self.queue else cell

    def learn(self, visit: Visit) -> None:
        self.learned.append(visit)


def metrics_of(sc, planner, seed=0):
    log = fly(sc, planner, run_seed(seed, 0))
    return log, flight_metrics(log.visits, log.path_t_s, log.path_x_m, log.path_y_m, sc.tracks, sc.events,
                               sc.horizon_s, sc.params)


def test_tsp_collects_sitting_animal_two_minutes_late():
    # Animal at the SE centre, fixes every 10 min for 2 h: events at 0, 60 and 120 min (Δt = 60).
    sc = scenario([(0, m, 500.0, -500.0) for m in range(0, 121, 10)], hours=2.0)
    planner = TspPlanner(sc.params)
    log, m = metrics_of(sc, planner)
    assert planner.tour == [0, 1, 3, 2]  # reaches cell 3 at the end of rounds 2, 6, 10, ...
    assert m.events_generated == 3
    # 0 -> collected at round 2; 60 min (round 60) -> round 62; 120 min -> round 122 > horizon.
    assert m.events_collected == 2
    assert m.delays_min.tolist() == pytest.approx([2.0, 2.0])
    assert m.voi_total == pytest.approx(2 * 10 * math.exp(-0.02 * 2))
    assert m.voi_curve[0] == pytest.approx(10 * math.exp(-0.04))  # by the end of hour 1
    assert m.voi_curve[1] == pytest.approx(m.voi_total) and len(m.voi_curve) == 2
    # Over cell 3 (distance 0) at rounds k = 2 mod 4, k = 2..118: 30 separate rounds.
    assert (m.encounters, m.encounter_episodes) == (30, 30)
    assert log.decisions == 121 and m.visits == 121  # start handover + one per round


def test_hovering_uav_meets_a_passing_animal_in_one_episode_and_collects_at_t0():
    # B walks from the NE centre to the NW centre (20 min) and back (40 min): 50 m/min,
    # within 200 m of NW from minute 16 to 24 inclusive = 9 rounds, one episode.
    # C sits 300 m from the NW centre from t = 0: its first fix is an event handed over at t = 0.
    fixes = [(0, 0, 500.0, 500.0), (0, 20, -500.0, 500.0), (0, 40, 500.0, 500.0),
             (1, 0, -200.0, 500.0), (1, 40, -200.0, 500.0)]
    sc = scenario(fixes, hours=40 / 60)
    planner = Scripted([])  # hovers over cell 0 every round
    _, m = metrics_of(sc, planner)
    assert m.events_generated == 4  # B: 0, 20 (move), 40 (move); C: 0
    assert m.events_collected == 2  # C's at t = 0 (delay 0) and B's at 20 min (delay 0)
    assert m.delays_min.tolist() == [0.0, 0.0]
    assert m.voi_total == pytest.approx(20.0)
    assert (m.encounters, m.encounter_episodes) == (9, 1)
    assert planner.learned[0].arrival_s == 0.0 and planner.learned[0].n_events == 1


def test_leg_in_progress_at_the_end_collects_nothing_but_still_meets_animals():
    # 0 -> 3 is a 2-round diagonal; 3 -> 0 would land at round 4, after the 3-round horizon.
    # An animal sits near the diagonal where the UAV is after one round: (207, -207).
    fixes = [(0, 0, 200.0, -200.0), (0, 3, 200.0, -200.0),  # event at t = 0 in cell 3
             (1, 2.5, -400.0, 400.0), (1, 3, -400.0, 400.0)]  # event at 2.5 min in cell 0
    sc = scenario(fixes, hours=3 / 60)
    log, m = metrics_of(sc, Scripted([3, 0]))
    assert [v.cell for v in log.visits] == [0, 3]
    assert [v.arrival_s for v in log.visits] == [0.0, 120.0]
    assert m.events_collected == 1 and m.delays_min.tolist() == [2.0]
    assert log.path_t_s[-1] == 240.0  # the unfinished leg is in the path
    assert (m.encounters, m.encounter_episodes) == (1, 1)


def test_same_seed_same_run_and_runs_are_independent():
    rng = np.random.default_rng(9)
    fixes = [(a, m, float(x), float(y)) for a in range(3) for m, (x, y) in
             zip(range(0, 600, 10), rng.uniform(-900, 900, size=(60, 2)), strict=False)]
    sc = scenario(fixes, hours=10.0)
    batch = run_planner(sc, "mdp", 4, seed=7)
    alone = run_once(sc, "mdp", seed=7, run_index=3)
    assert alone.voi_total == batch[3].voi_total and alone.delays_min.tolist() == batch[3].delays_min.tolist()
    again = run_planner(sc, "mdp", 4, seed=7)
    assert [r.voi_total for r in again] == [r.voi_total for r in batch]
    other = run_planner(sc, "mdp", 4, seed=8)
    assert [r.voi_total for r in other] != [r.voi_total for r in batch]
    assert len({r.voi_total for r in batch}) > 1  # the runs differ from each other


def test_planner_returning_a_bad_cell_is_an_error():
    sc = scenario([(0, 0, 500.0, -500.0), (0, 10, 500.0, -500.0)], hours=0.5)
    with pytest.raises(ValueError, match="outside"):
        fly(sc, Scripted([7]), run_seed(0, 0))
    log = fly(sc, Scripted([np.int64(3)]), run_seed(0, 0))  # numpy integers are fine
    assert log.visits[1].cell == 3


def test_scenario_pickles_without_its_caches_and_runs_the_same_elsewhere():
    import pickle

    fixes = [(0, m, 500.0 - 20 * m, -500.0 + 15 * m) for m in range(0, 300, 10)]
    sc = scenario(fixes, hours=5.0)
    here = run_once(sc, "mdp", seed=3, run_index=2)
    blob = pickle.dumps(sc)
    assert "cell_buffers" not in pickle.loads(blob).__dict__
    there = run_once(pickle.loads(blob), "mdp", seed=3, run_index=2)
    assert (there.voi_total, there.encounters, there.visits) == (here.voi_total, here.encounters, here.visits)


def test_visits_hand_out_read_only_events():
    sc = scenario([(0, 0, -500.0, 500.0), (0, 90, -500.0, 500.0)], hours=1.0)
    log = fly(sc, Scripted([]), run_seed(0, 0))
    with pytest.raises(ValueError, match="read-only"):
        log.visits[0].event_times_s[0] = 5.0
