"""`uavmon mission convert IN OUT`: between .waypoints, .plan, GeoJSON and KML.

The formats differ in what they hold beyond the items; the command says what the output
drops or fills with a default instead of inventing values silently.
"""

from __future__ import annotations

import argparse
import dataclasses

from uavmon.cli.mission_options import add_limit_arguments, limits_from, parse_metres
from uavmon.errors import BadInput
from uavmon.mission.files import MissionFormat
from uavmon.mission.mission import Mission


def add_parser(actions: argparse._SubParsersAction) -> None:
    parser = actions.add_parser("convert", help="convert a mission file to another format",
                                description="Read IN, check it, write OUT; formats from the extensions.")
    parser.add_argument("input", metavar="IN")
    parser.add_argument("output", metavar="OUT")
    parser.add_argument("--from", dest="from_format", default=None, help="read IN as this format")
    parser.add_argument("--to", dest="to_format", default=None, help="write OUT as this format")
    parser.add_argument("--home", default=None, metavar="LAT,LON",
                        help="home position, for outputs that need one when IN has none")
    parser.add_argument("--home-alt", default=None, metavar="M", help="home altitude AMSL in metres")
    add_limit_arguments(parser)
    parser.set_defaults(func=run)


def conversion_notes(mission: Mission, target: MissionFormat, source: str) -> list[str]:
    """What the `target` file cannot carry or gets by default, in words."""
    from uavmon.mission.files import lost_parts
    from uavmon.mission.qgc_plan import QGC_CRUISE_SPEED, QGC_HOVER_SPEED

    notes = []
    lost = lost_parts(mission, target)
    if lost:
        notes.append(f"{target.name} cannot carry {', '.join(lost)}: not written")
    if target.name == "plan":
        if mission.cruise_speed_mps is None:
            notes.append(f"{source} gives no speeds: the plan gets QGroundControl's defaults "
                         f"(cruise {QGC_CRUISE_SPEED:g}, hover {QGC_HOVER_SPEED:g} m/s)")
        if mission.firmware is None:
            notes.append(f"{source} gives no firmware: the plan says firmwareType 0 (generic)")
    if mission.home is not None and mission.home.alt_amsl_m is None and "home_alt" in target.carries:
        notes.append("home altitude unknown: written as 0")
    return notes


def run(args: argparse.Namespace) -> int:
    from uavmon.atomic import check_output_file
    from uavmon.geo.frame import parse_latlon
    from uavmon.mission.files import format_of, read_mission, write_mission
    from uavmon.mission.mission import Home
    from uavmon.mission.safety import check_mission

    source = format_of(args.input, args.from_format)
    target = format_of(args.output, args.to_format)
    check_output_file(args.output, "OUT")
    home_alt = parse_metres("--home-alt", args.home_alt)
    mission = read_mission(args.input, source.name)
    if args.home is not None:
        lat, lon = parse_latlon(args.home, "--home")
        mission = dataclasses.replace(mission, home=Home.from_deg(lat, lon, home_alt))
    elif home_alt is not None:
        if mission.home is None:
            raise BadInput("--home-alt: the input has no home position; give --home LAT,LON too")
        mission = dataclasses.replace(mission, home=Home.from_deg(mission.home.lat_deg, mission.home.lon_deg,
                                                                  home_alt))
    check_mission(mission, limits_from(args))
    notes = conversion_notes(mission, target, f"the {source.name} file")
    speed = mission.speed_item_mps()
    if "speeds" in target.carries and mission.cruise_speed_mps is None and speed is not None:
        mission = dataclasses.replace(mission, cruise_speed_mps=speed, hover_speed_mps=speed)
        notes = [n for n in notes if "gives no speeds" not in n]
        notes.append(f"cruise and hover speeds taken from the DO_CHANGE_SPEED item ({speed:.1f} m/s)")
    write_mission(args.output, mission, target.name)
    print(f"wrote {args.output} ({target.name}): {len(mission.items)} items "
          f"from {args.input} ({source.name})")
    for note in notes:
        print(f"note: {note}")
    return 0
