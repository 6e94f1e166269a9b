"""The offline simulator: the paper's experiment, one decision at a time.

- `scenario`: what every run of a scenario shares (grid, tracks, events), built once.
- `heads`: the cluster heads' buffers and their handover on arrival.
- `engine`: one run of one planner (`fly`), stepping from decision to decision.
- `metrics`: per-run metrics from what a flight also has (visits, path, tracks, events).
- `encounters`: animals within r of the UAV, per round and as episodes, vectorised.
- `batch`: many runs with stable per-run seeds, and their summary for the JSON.
- `per_round`: a plain per-round loop of the same model, the check (and benchmark
  baseline) for `engine` + `metrics`.
- `references`: the rows printed beside the planners (`--reference`): A × events, the
  clairvoyant (`clairvoyant`, `oracle`), the relaxation bound (`relaxation`) and the exact
  optimum (`optimum`), the last two counting VoI as `collectable` groups the events.
"""

from uavmon.model.grid import START_CELL
from uavmon.sim.batch import run_planner, run_seed
from uavmon.sim.engine import FlightLog, fly
from uavmon.sim.metrics import RunMetrics, flight_metrics
from uavmon.sim.scenario import Scenario, prepare_scenario

__all__ = [
    "START_CELL",
    "FlightLog",
    "RunMetrics",
    "Scenario",
    "flight_metrics",
    "fly",
    "prepare_scenario",
    "run_planner",
    "run_seed",
]
