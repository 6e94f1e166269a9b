"""The paper's comparison on real tracks: buffalo, aligned starts, 700 h, 100 km, 4x4, ε = 0.2.

What the paper claims and this reproduces: MDP collects more VoI than TSP and random, TSP
more than random; TSP's median delay is about 200 min with tight quartiles. What it does
not reproduce: on these tracks greedy collects more VoI than MDP (docs/results.md).
"""


import pytest

from tools.shared_data import DATASETS
from uavmon.model.params import ModelParams
from uavmon.sim.batch import run_planner
from uavmon.sim.scenario import prepare_scenario
from uavmon.sim.summary import summarise
from uavmon.traces import load_tracks


@pytest.mark.slow
def test_buffalo_mdp_beats_tsp_and_random_and_tsp_delays_match_the_paper():
    params = ModelParams()
    tracks = load_tracks(DATASETS / "buffalo.csv", area_w_m=params.area_w_m, area_h_m=params.area_h_m,
                         align_starts=True)
    sc = prepare_scenario(tracks, params, hours=700.0)
    res = {name: summarise(name, run_planner(sc, name, 10, seed=0), {})
           for name in ("mdp", "tsp", "random", "greedy")}
    voi = {name: r["voi_total"]["mean"] for name, r in res.items()}
    assert voi["mdp"] > voi["tsp"] > voi["random"]
    assert voi["greedy"] > voi["random"]
    tsp = res["tsp"]["delay_minutes"]
    assert 180 <= tsp["median"] <= 220
    assert tsp["q3"] - tsp["q1"] <= 250  # tight: the fixed tour revisits every cell each 400 min
    for other in ("mdp", "random", "greedy"):
        d = res[other]["delay_minutes"]
        assert tsp["q3"] - tsp["q1"] < d["q3"] - d["q1"]
    assert res["tsp"]["voi_total"]["std"] == 0.0  # the fixed tour does not depend on the seed
