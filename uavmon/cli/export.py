"""`uavmon export`: a planner's flight as a mission file a ground station loads as is.

    uavmon export --planner tsp --grid 4 --origin 0.293,36.899 --alt 100 -o tour.plan
    uavmon export --planner mdp --train zebra --steps 32 -o mdp.waypoints

The network (grid over --area-km) is centred on --origin; home is the start cell's centre
(the top-left cell). The mission is checked (inside the area, under --alt-limit, at most
--max-items) before anything is written.
"""

from __future__ import annotations

import argparse

from uavmon.cli.mission_options import add_limit_arguments, limits_from, parse_metres
from uavmon.mission.mission import Mission
from uavmon.model.vehicle import VehicleProfile

DEFAULT_SPEED = "model"


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("export", help="write a planner's flight as a mission file",
                              description=__doc__.split("\n\n")[0],
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--planner", required=True, help="tsp, mdp, greedy or random")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="the mission file to write")
    p.add_argument("--format", default=None, help="waypoints, plan, geojson or kml (default: from FILE's "
                   "extension)")
    net = p.add_argument_group("network")
    net.add_argument("--grid", default="4", metavar="N|RxC", help="cells per side (default: 4)")
    net.add_argument("--area-km", default="100", metavar="KM|WxH", help="network side in km (default: 100)")
    net.add_argument("--origin", default=None, metavar="LAT,LON",
                     help="centre of the network (default: near Nanyuki, Kenya, 0.2930,36.8990)")
    fl = p.add_argument_group("flight")
    fl.add_argument("--alt", default="100", metavar="M", help="altitude above home, metres (default: 100)")
    fl.add_argument("--frame", default="relative", choices=("relative", "terrain"),
                    help="altitude frame: relative to home (6) or above terrain (11) (default: relative)")
    fl.add_argument("--hold", default="0", metavar="S", help="hover time at each cluster head (default: 0)")
    fl.add_argument("--accept-radius", default="0", metavar="M",
                    help="waypoint acceptance radius; 0 = the autopilot's own (default: 0)")
    fl.add_argument("--speed", default=DEFAULT_SPEED, metavar="MPS|none",
                    help="cruise speed for DO_CHANGE_SPEED; 'none' leaves the vehicle's (default: the "
                         "model's 1 km per 60 s round, 16.7 m/s)")
    fl.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="the aircraft (unlimited, quad, fixed-wing or a TOML profile): its cruise speed "
                         "unless --speed, and for a fixed-wing a loiter circle at each cell "
                         "(default: unlimited)")
    fl.add_argument("--end", default="rtl", choices=("rtl", "loiter"),
                    help="after the last cell: return to launch, or loiter there (default: rtl)")
    fl.add_argument("--firmware", default="ardupilot", choices=("ardupilot", "px4"),
                    help="firmware the .plan is made for (default: ardupilot)")
    fl.add_argument("--home", default=None, metavar="LAT,LON",
                    help="launch and return point inside the network (default: the start cell's centre)")
    fl.add_argument("--home-alt", default=None, metavar="M",
                    help="home altitude AMSL, for files that record it (default: unknown, written as 0)")
    ro = p.add_argument_group("planner")
    ro.add_argument("--cycles", default=None, metavar="N", help="times a repeating tour (tsp) is flown "
                    "(default: 1)")
    ro.add_argument("--steps", default=None, metavar="N", help="decisions to export for other planners "
                    "(default: one per cell)")
    ro.add_argument("--train", default=None, metavar="DATASET",
                    help="train a learning planner (mdp, greedy) offline on zebra, tortoise or a Movebank "
                         "CSV, then export its greedy (epsilon = 0) rollout")
    ro.add_argument("--hours", default=None, metavar="H", help="training span (default: the dataset's)")
    ro.add_argument("--epsilon", default="0.2", metavar="E", help="exploration while training (default: 0.2)")
    ro.add_argument("--gamma", default="0.9", metavar="G", help="discount factor (default: 0.9)")
    ro.add_argument("--dt-stay", default="60", metavar="MIN", help="stay event interval (default: 60)")
    ro.add_argument("--seed", default="0", metavar="S", help="seed of training and tie-breaks (default: 0)")
    add_limit_arguments(p)
    p.set_defaults(func=run)


def _speed(text: str, model_speed: float) -> float | None:
    """--speed: the model's (the vehicle's, when it has one) by default, or 'none', or m/s."""
    from uavmon.option_values import positive_float

    if text == DEFAULT_SPEED:
        return model_speed
    if text.strip().lower() == "none":
        return None
    return positive_float("--speed", text)


def _count(option: str, text: str | None) -> int | None:
    from uavmon.option_values import positive_int

    return None if text is None else positive_int(option, text, maximum=100_000)


def run(args: argparse.Namespace) -> int:
    from uavmon.atomic import check_output_file
    from uavmon.cli.mission_convert import conversion_notes
    from uavmon.geo import DEFAULT_ORIGIN, NetworkArea, parse_latlon
    from uavmon.mission.builder import MissionOptions, build_mission
    from uavmon.mission.files import format_of, write_mission
    from uavmon.mission.rollout import planner_cells
    from uavmon.mission.summary import summarise, summary_lines
    from uavmon.model.energy import check_vehicle
    from uavmon.model.grid import Grid, parse_grid
    from uavmon.model.vehicle import vehicle_profile
    from uavmon.option_values import positive_float, seed_value, unit_float
    from uavmon.sim.scenario_options import ScenarioOptions, build_scenario, parse_area

    target = format_of(args.output, args.format)
    check_output_file(args.output, "--output")
    planner = args.planner.strip()
    rows, cols = parse_grid(args.grid)
    width_km, height_km = parse_area(args.area_km)
    origin = DEFAULT_ORIGIN if args.origin is None else parse_latlon(args.origin)
    vehicle = vehicle_profile(args.vehicle)
    scenario_options = ScenarioOptions(
        dataset=args.train or "", rows=rows, cols=cols, epsilon=unit_float("--epsilon", args.epsilon),
        gamma=unit_float("--gamma", args.gamma),
        hours=None if args.hours is None else positive_float("--hours", args.hours),
        area_w_km=width_km, area_h_km=height_km, seed=seed_value(args.seed),
        dt_stay_min=positive_float("--dt-stay", args.dt_stay), vehicle=vehicle,
        **({} if vehicle.cruise_speed_mps is None else {"speed_mps": vehicle.cruise_speed_mps}))
    params = scenario_options.params()
    check_vehicle(vehicle, params)
    options = MissionOptions(
        alt_m=positive_float("--alt", args.alt), hold_s=_non_negative("--hold", args.hold),
        accept_radius_m=_non_negative("--accept-radius", args.accept_radius),
        speed_mps=_speed(args.speed, params.speed_mps), end=args.end, altitude_frame=args.frame,
        stay_s=params.round_s, firmware=args.firmware,
        home_alt_amsl_m=parse_metres("--home-alt", args.home_alt), limits=limits_from(args),
        home_latlon=None if args.home is None else parse_latlon(args.home, "--home"),
        loiter_radius_m=vehicle.loiter_radius_m if vehicle.fixed_wing else None)
    grid = Grid(rows, cols, params.area_w_m, params.area_h_m)
    scenario = build_scenario(scenario_options) if args.train else None
    rollout = planner_cells(planner, params, grid, steps=_count("--steps", args.steps),
                            cycles=_count("--cycles", args.cycles), seed=scenario_options.seed,
                            scenario=scenario)
    area = NetworkArea.at(grid, *origin)
    mission = build_mission(rollout.cells, area, options)
    write_mission(args.output, mission, target.name)
    print(f"wrote {args.output} ({target.name}): {rollout.description}")
    for line in summary_lines(mission, summarise(mission)):
        print(line)
    for note in [*conversion_notes(mission, target, "the export"), *battery_notes(mission, vehicle)]:
        print(f"note: {note}")
    return 0


def battery_notes(mission: Mission, vehicle: VehicleProfile) -> list[str]:
    """A note when the mission needs more than one battery (the file has no swaps in it)."""
    from uavmon.mission.summary import summarise
    from uavmon.model.energy import cruise_wh, hold_wh

    summary = summarise(mission)
    if not vehicle.limited or summary.flight_s is None:
        return []
    need = cruise_wh(vehicle, summary.flight_s - summary.hold_s) + hold_wh(vehicle, summary.hold_s)
    spare = vehicle.energy_wh - vehicle.reserve_wh
    if need <= spare:
        return []
    return [f"the mission takes about {need:.0f} Wh, more than the {spare:.0f} Wh the {vehicle.name}'s "
            "battery has above its reserve: fly it in parts, with a swap between them"]


def _non_negative(option: str, text: str) -> float:
    from uavmon.errors import BadInput

    value = parse_metres(option, text)
    if value < 0:
        raise BadInput(f"{option}: must not be negative, got {text!r}")
    return value
