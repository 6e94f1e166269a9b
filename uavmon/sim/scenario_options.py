"""The scenario options shared by `uavmon simulate`, `uavmon sweep` and `uavmon-fly`.

`scenario_options(args)` validates them (as typed, strings) into `ScenarioOptions`, one clear
`BadInput` line per bad value, exit 2; `build_scenario(options)` loads the tracks and prepares
the shared `Scenario`. The command line registers the options (`uavmon.cli.scenario_arguments`); a sweep
builds one `ScenarioOptions` per cell from the same text, so both refuse the same values.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from typing import Any

from uavmon.errors import BadInput
from uavmon.model.energy import check_vehicle
from uavmon.model.grid import START_CELL, parse_grid
from uavmon.model.params import ModelParams
from uavmon.model.tracks import Tracks
from uavmon.model.vehicle import VehicleProfile, vehicle_profile
from uavmon.option_values import positive_float, seed_value, unit_float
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
        "start_cell": START_CELL,
        "run_seed": "numpy.random.SeedSequence([seed, run_index])",
        "animals": tracks.n_animals,
        "fixes_in_span": int((tracks.t_s <= scenario.horizon_s).sum()),
        "rows_skipped": dict(tracks.skipped),
    })
    if options.vehicle != ScenarioOptions().vehicle:
        data["vehicle"] = options.vehicle.to_dict()
    return data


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
