"""`uavmon mission show FILE`: validate a mission file, then list its items and a summary."""

from __future__ import annotations

import argparse
import json

from uavmon.cli.mission_options import add_limit_arguments, limits_from


def add_parser(actions: argparse._SubParsersAction) -> None:
    parser = actions.add_parser("show", help="validate a mission file and list its items",
                                description="Read and check a mission file (format from its extension), "
                                            "then print its items as a table and a summary.")
    parser.add_argument("file", metavar="FILE", help=".waypoints, .plan, .geojson or .kml")
    parser.add_argument("--format", default=None, help="read as this format whatever the extension")
    parser.add_argument("--json", action="store_true", help="print items and summary as JSON instead")
    add_limit_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uavmon.mission.files import format_of, read_mission
    from uavmon.mission.safety import check_mission
    from uavmon.mission.summary import format_table, summarise, summary_json, summary_lines

    fmt = format_of(args.file, args.format)
    mission = read_mission(args.file, fmt.name)
    check_mission(mission, limits_from(args))
    if args.json:
        print(json.dumps(summary_json(mission), indent=2, allow_nan=False))
        return 0
    print(f"{args.file} ({fmt.name}): valid")
    print(format_table(mission))
    for line in summary_lines(mission, summarise(mission)):
        print(line)
    return 0
