"""`uavmon mission upload FILE --connect CONN`: send a mission file to a vehicle.

The file is read and checked (the same safety limits as every command that writes a
mission) before anything goes on the link; the transfer is the robust one of
`uavmon.mavlink` (timeouts, retries, NACK-tolerant) and is verified by reading the mission
back unless `--no-verify`. `--type fence` sends the file's geofence (a .plan's inclusion
polygon, or items that are fence vertices), `--type rally` its rally points.
"""

from __future__ import annotations

import argparse

from uavmon.cli.link_options import add_link_arguments, connect, link_options_from
from uavmon.cli.mission_options import add_limit_arguments, limits_from
from uavmon.cli.transfer_progress import ProgressLine, say
from uavmon.errors import BadInput

MISSION_TYPES = ("mission", "fence", "rally")
FENCE_COMMANDS = frozenset({5001, 5002, 5003, 5004})  # NAV_FENCE_POLYGON_VERTEX_* / CIRCLE_*
RALLY_COMMAND = 5100


def add_type_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--type", dest="mission_type", default="mission", metavar="TYPE",
                        help="which list on the vehicle: mission (default), fence or rally")


def mission_type_from(text: str) -> int:
    from uavmon.mission.items import MissionType

    if text not in MISSION_TYPES:
        raise BadInput(f"--type: expected one of {', '.join(MISSION_TYPES)}, got {text!r}")
    return int(MissionType[text.upper()])


def add_parser(actions: argparse._SubParsersAction) -> None:
    parser = actions.add_parser(
        "upload", help="send a mission file to a vehicle, verified by read-back",
        description="Read FILE (.waypoints, .plan, .geojson, .kml), check it, upload it to the "
                    "vehicle at --connect and read it back to verify.")
    parser.add_argument("file", metavar="FILE")
    parser.add_argument("--format", default=None, help="read FILE as this format (default: by extension)")
    add_type_argument(parser)
    parser.add_argument("--verify", action=argparse.BooleanOptionalAction, default=True,
                        help="read the mission back and compare it item by item (default: on)")
    add_link_arguments(parser)
    add_limit_arguments(parser)
    parser.set_defaults(func=run)


def items_to_send(mission, mission_type: int, path: str) -> list:
    """The file's items for the list `mission_type`, or BadInput saying why there are none."""
    from uavmon.mission.items import MissionType
    from uavmon.mission.mission import command_name

    items = list(mission.items)
    if mission_type == MissionType.MISSION:
        return items
    if mission_type == MissionType.FENCE:
        if mission.fence:
            return mission.fence_items()
        wanted, what = FENCE_COMMANDS, "a geofence (a .plan geoFence polygon, or fence vertex items)"
    else:
        wanted, what = frozenset({RALLY_COMMAND}), "rally points (NAV_RALLY_POINT items)"
    stray = next((item for item in items if item.command not in wanted), None)
    if not items or stray is not None:
        detail = "" if stray is None else f"; item {stray.seq} is {command_name(stray.command)}"
        raise BadInput(f"{path}: --type {MissionType(mission_type).name.lower()} needs {what}{detail}")
    return items


def home_item(mission):
    """The file's home as an item, for ArduPilot's seq 0 if the vehicle reports no home."""
    from uavmon.mission.items import CMD_NAV_WAYPOINT, FRAME_GLOBAL, MissionItem

    home = mission.home
    if home is None:
        return None
    return MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=home.x, y=home.y, z=home.alt_or_zero)


def run(args: argparse.Namespace) -> int:
    from uavmon.mission.files import format_of, read_mission
    from uavmon.mission.items import MissionType
    from uavmon.mission.safety import check_mission

    mission_type = mission_type_from(args.mission_type)
    fmt = format_of(args.file, args.format)
    limits = limits_from(args)
    options = link_options_from(args)
    mission = read_mission(args.file, fmt.name)
    if mission_type == MissionType.MISSION:
        check_mission(mission, limits)
    items = items_to_send(mission, mission_type, args.file)
    kind = MissionType(mission_type).name.lower()
    if mission_type == MissionType.MISSION and mission.fence:
        say(f"note: {args.file} also has a geofence; upload it with --type fence")
    with connect(options, say) as vehicle:
        from uavmon.fly.preflight import Preflight

        progress = ProgressLine(f"uploading {len(items)} {kind} items")
        # A vehicle that has just booted may refuse it for want of mission storage: wait.
        Preflight(vehicle, say).upload_when_storage_ready(
            lambda: vehicle.upload_mission(items, mission_type, verify=False, home=home_item(mission),
                                           progress=progress))
        progress.finish()
        if args.verify:
            say("verifying by read-back ...")
            vehicle.missions.verify(items, mission_type)
    checked = ", verified by read-back" if args.verify else " (not verified)"
    print(f"uploaded {len(items)} {kind} items from {args.file} to {vehicle.description}{checked}")
    return 0
