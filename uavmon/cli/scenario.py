"""The scenario options shared by `uavmon simulate`, `uavmon sweep` and `uavmon-fly`.

`add_scenario_arguments(parser)` registers them; `scenario_options(args)` validates them
into `ScenarioOptions` (one clear `BadInput` line per bad value, exit 2);
`build_scenario(options)` loads the tracks and prepares the shared `Scenario`.
Options are parsed as strings and checked here, so each error names the option and value.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from typing import Any

from uavmon.errors import BadInput
from uavmon.model.energy import check_vehicle
from uavmon.model.grid import parse_grid
from uavmon.model.params import ModelParams
from uavmon.model.tracks import Tracks
from uavmon.model.vehicle import VehicleProfile, vehicle_profile
from uavmon.sim.scenario import Scenario, prepare_scenario

DEFAULT_DATASET = "zebra"
MAX_CELLS = 2500  # 50 x 50: the leg tables grow with the square of the cell count
MAX_HOURS = 100_000.0  # about 11 years of rounds
PAPER_SPEED_MPS = ModelParams().speed_mps  # Table 1: 1 km per 60-s round
MAX_SPEED_MPS = 340.0  # the speed of sound: anything above is a typo


@dataclass(frozen=True)
class ScenarioOptions:
    """Everything that defines a scenario, validated."""

    dataset: str = DEFAULT_DATASET
    rows: int = 4
    cols: int = 4
    epsilon: float = 0.2
    gamma: float = 0.9
    hours: float | None = None  # None: the dataset's default (see `resolve_hours`)
    area_w_km: float = 100.0
    area_h_km: float = 100.0
    seed: int = 0
    align_starts: bool = False
    true_scale: bool = False
    keep_aspect: bool = False
    dt_stay_min: float = 60.0
    speed_mps: float = PAPER_SPEED_MPS
    vehicle: VehicleProfile = field(default_factory=lambda: vehicle_profile(None))  # unlimited

    def params(self) -> ModelParams:
        return ModelParams(area_w_m=self.area_w_km * 1000.0, area_h_m=self.area_h_km * 1000.0,
                           rows=self.rows, cols=self.cols, epsilon=self.epsilon, gamma=self.gamma,
                           dt_stay_s=self.dt_stay_min * 60.0, speed_mps=self.speed_mps)

    def tracks_source(self) -> TracksSource:
        """What the tracks depend on (not the grid nor the planner's parameters)."""
        return TracksSource(self.dataset, self.area_w_km * 1000.0, self.area_h_km * 1000.0, self.true_scale,
                            self.align_starts, self.keep_aspect, self.seed)


@dataclass(frozen=True)
class TracksSource:
    """The arguments of `load_tracks` for a scenario; hashable, so a sweep worker can cache by it."""

    dataset: str
    area_w_m: float
    area_h_m: float
    true_scale: bool
    align_starts: bool
    keep_aspect: bool
    seed: int

    def load(self) -> Tracks:
        from uavmon.traces import load_tracks

        tracks = load_tracks(self.dataset, area_w_m=self.area_w_m, area_h_m=self.area_h_m,
                             true_scale=self.true_scale, align_starts=self.align_starts,
                             keep_aspect=self.keep_aspect, seed=self.seed)
        if tracks.n_fixes == 0:
            raise BadInput(f"--dataset {self.dataset}: no usable fixes")
        return tracks


def add_scenario_arguments(parser: argparse.ArgumentParser, many_datasets: bool = False) -> None:
    """The scenario options; `many_datasets` makes --dataset repeatable (a list, default [zebra])."""
    g = parser.add_argument_group("scenario")
    if many_datasets:
        g.add_argument("--dataset", action="append", metavar="NAME|PATH",
                       help="as for simulate; repeat it to sweep several datasets (default: zebra)")
    else:
        g.add_argument("--dataset", default=DEFAULT_DATASET, metavar="NAME|PATH",
                       help="zebra or tortoise (synthetic, optionally zebra:animals=N,days=D,interval=MIN), "
                            "or a Movebank CSV (default: %(default)s)")
    g.add_argument("--grid", default="4", metavar="N|RxC", help="cells per side, or rows x cols (default: 4)")
    g.add_argument("--epsilon", default="0.2", metavar="E",
                   help="MDP exploration probability in [0, 1] (default: 0.2)")
    g.add_argument("--gamma", default="0.9", metavar="G", help="MDP discount factor in [0, 1] (default: 0.9)")
    g.add_argument("--hours", default=None, metavar="H",
                   help="simulated span (default: 70 for zebra, 200 for tortoise, the whole track otherwise)")
    g.add_argument("--area-km", default="100", metavar="KM|WxH",
                   help="network side in km, or width x height (default: 100)")
    g.add_argument("--seed", default="0", metavar="S", help="seed of the synthetic tracks and of run k's "
                   "randomness, SeedSequence([S, k]) (default: 0)")
    g.add_argument("--align-starts", action="store_true", help="put every animal's first fix at t = 0")
    g.add_argument("--true-scale", action="store_true", help="keep the tracks' real size instead of fitting "
                   "their bounding box into the network")
    g.add_argument("--keep-aspect", action="store_true", help="fit the bounding box without stretching it")
    g.add_argument("--dt-stay", default="60", metavar="MIN",
                   help="an animal staying in a cell makes one event every MIN minutes (default: 60)")
    g.add_argument("--speed", default=None, metavar="M/S",
                   help="the UAV's cruise speed; legs take whole rounds at it (default: the paper's "
                        "1 km per 60-s round). A real copter flies slower (ArduCopter SITL tops out "
                        "near 11 m/s): plan a flight at a speed it keeps")
    g.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                   help="the aircraft and its battery: unlimited (the paper's, default), quad, fixed-wing, "
                        "or a TOML profile (see `uavmon vehicle show quad`); its speed unless --speed")


def scenario_options(args: argparse.Namespace) -> ScenarioOptions:
    """Validate the parsed scenario options; BadInput names the first bad one."""
    rows, cols = parse_grid(args.grid)
    if rows * cols > MAX_CELLS:
        raise BadInput(f"--grid: at most {MAX_CELLS} cells, got {args.grid!r} ({rows * cols} cells)")
    width, height = parse_area(args.area_km)
    hours = None if args.hours is None else positive_float("--hours", args.hours)
    if hours is not None and hours > MAX_HOURS:
        raise BadInput(f"--hours: at most {MAX_HOURS:g}, got {args.hours!r}")
    dataset = str(args.dataset).strip()
    if not dataset:
        raise BadInput("--dataset: empty; expected zebra, tortoise or the path of a Movebank CSV")
    vehicle = vehicle_profile(getattr(args, "vehicle", None))
    options = ScenarioOptions(
        dataset=dataset, rows=rows, cols=cols,
        epsilon=unit_float("--epsilon", args.epsilon), gamma=unit_float("--gamma", args.gamma),
        hours=hours, area_w_km=width, area_h_km=height, seed=seed_value(args.seed),
        align_starts=bool(args.align_starts), true_scale=bool(args.true_scale),
        keep_aspect=bool(args.keep_aspect), dt_stay_min=positive_float("--dt-stay", args.dt_stay),
        speed_mps=speed_value(getattr(args, "speed", None), vehicle.cruise_speed_mps), vehicle=vehicle,
    )
    check_vehicle(vehicle, options.params())
    return options


def speed_value(text: str | None, default: float | None = None) -> float:
    """--speed: `default` (else the paper's speed) when not given; one line naming a bad value."""
    if text is None:
        return PAPER_SPEED_MPS if default is None else default
    speed = positive_float("--speed", text)
    if speed > MAX_SPEED_MPS:
        raise BadInput(f"--speed: at most {MAX_SPEED_MPS:g} m/s, got {text!r}")
    return speed


def build_scenario(options: ScenarioOptions) -> Scenario:
    """Load the dataset into the network and prepare events for the simulated span."""
    return scenario_from_tracks(options, options.tracks_source().load())


def scenario_from_tracks(options: ScenarioOptions, tracks: Tracks) -> Scenario:
    """The scenario of `options` over tracks loaded from `options.tracks_source()`."""
    return prepare_scenario(tracks, options.params(), resolve_hours(options, tracks.t_s.max()),
                            label=options.dataset)


def resolve_hours(options: ScenarioOptions, last_fix_s: float) -> float:
    """--hours, else the paper's span for a built-in dataset, else up to the last fix."""
    from uavmon.traces import default_hours

    if options.hours is not None:
        return options.hours
    default = default_hours(options.dataset)
    if default is not None:
        return default
    if last_fix_s <= 0:
        raise BadInput(f"--dataset {options.dataset}: the tracks span no time; give --hours")
    return float(last_fix_s) / 3600.0


def scenario_parameters(options: ScenarioOptions, scenario: Scenario) -> dict[str, Any]:
    """Every parameter a run used, for the result JSON's `parameters`."""
    data = scenario.params.to_dict()
    tracks = scenario.tracks
    data.update({
        "dataset": options.dataset,
        "hours": scenario.horizon_s / 3600.0,
        "seed": options.seed,
        "grid": f"{options.rows}x{options.cols}",
        "area_km": [options.area_w_km, options.area_h_km],
        "dt_stay_min": options.dt_stay_min,
        "align_starts": options.align_starts,
        "true_scale": options.true_scale,
        "keep_aspect": options.keep_aspect,
        "start_cell": 0,
        "run_seed": "numpy.random.SeedSequence([seed, run_index])",
        "animals": tracks.n_animals,
        "fixes_in_span": int((tracks.t_s <= scenario.horizon_s).sum()),
        "rows_skipped": dict(tracks.skipped),
    })
    if options.vehicle != ScenarioOptions().vehicle:
        data["vehicle"] = options.vehicle.to_dict()
    return data


# -- value parsers: one line naming the option and the value ------------------------------
def _number(option: str, text: str) -> float:
    try:
        value = float(str(text).strip())
    except ValueError:
        raise BadInput(f"{option}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise BadInput(f"{option}: expected a finite number, got {text!r}")
    return value


def positive_float(option: str, text: str) -> float:
    value = _number(option, text)
    if value <= 0:
        raise BadInput(f"{option}: must be positive, got {text!r}")
    return value


def unit_float(option: str, text: str) -> float:
    value = _number(option, text)
    if not 0.0 <= value <= 1.0:
        raise BadInput(f"{option}: must be within [0, 1], got {text!r}")
    return value


def positive_int(option: str, text: str, maximum: int = 1_000_000) -> int:
    try:
        value = int(str(text).strip())
    except ValueError:
        raise BadInput(f"{option}: expected a whole number, got {text!r}") from None
    if not 1 <= value <= maximum:
        raise BadInput(f"{option}: must be within 1..{maximum}, got {text!r}")
    return value


def seed_value(text: str) -> int:
    try:
        value = int(str(text).strip())
    except ValueError:
        raise BadInput(f"--seed: expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise BadInput(f"--seed: must not be negative, got {text!r}")
    return value


def parse_area(text: str) -> tuple[float, float]:
    """`100` (a 100 km square) or `100x60` (width x height), in km."""
    raw = str(text).strip().lower()
    parts = raw.split("x") if "x" in raw else [raw, raw]
    if len(parts) != 2 or not all(p.strip() for p in parts):
        raise BadInput(f"--area-km: expected KM or WIDTHxHEIGHT, got {text!r}")
    width, height = (positive_float("--area-km", p) for p in parts)
    if max(width, height) > 20_000:
        raise BadInput(f"--area-km: at most 20000 km a side, got {text!r}")
    return width, height
