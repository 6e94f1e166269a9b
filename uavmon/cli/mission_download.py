"""`uavmon mission download --connect CONN -o FILE`: save a vehicle's mission to a file.

The format comes from FILE's extension (or --format) and is checked before connecting;
the file is written atomically once the whole list has arrived, so a failed download
leaves nothing behind. Home comes from the vehicle (ArduPilot's seq 0, else its
HOME_POSITION), or from --home when the vehicle reports none and the format needs one.
"""

from __future__ import annotations

import argparse
import dataclasses

from uavmon.cli.link_options import add_link_arguments, connect, link_options_from
from uavmon.cli.mission_upload import add_type_argument, mission_type_from
from uavmon.cli.transfer_progress import ProgressLine, say

HOME_WAIT_S = 2.0
FENCE_VERTEX_INCLUSION = 5001


def add_parser(actions: argparse._SubParsersAction) -> None:
    parser = actions.add_parser(
        "download", help="save a vehicle's mission to a file",
        description="Read the mission (or fence, rally points) from the vehicle at --connect and "
                    "write it to FILE in the format of its extension.")
    parser.add_argument("-o", "--output", required=True, metavar="FILE")
    parser.add_argument("--format", default=None, help="write FILE as this format (default: by extension)")
    add_type_argument(parser)
    parser.add_argument("--home", default=None, metavar="LAT,LON",
                        help="home for formats that need one, if the vehicle reports none")
    add_link_arguments(parser)
    parser.set_defaults(func=run)


def vehicle_home(vehicle, download, wait: bool):
    """Home as the vehicle knows it: ArduPilot's seq-0 item, else HOME_POSITION (waited for
    briefly when `wait`, i.e. when there is no --home to fall back on)."""
    from uavmon.mavlink import LinkTimeout
    from uavmon.mission.mission import Home

    if download.home is not None:
        return Home(download.home.x, download.home.y, download.home.z)
    home = vehicle.telemetry.home
    if home is None and wait:
        try:
            home = vehicle.telemetry.wait_until(lambda s: s.home is not None, HOME_WAIT_S,
                                                "HOME_POSITION", fail_on_loss=False).home
        except LinkTimeout:
            return None
    return None if home is None else Home.from_deg(home.lat_deg, home.lon_deg, home.alt_amsl_m)


def as_mission(items, mission_type: int, home, firmware: str | None, fmt):
    """The downloaded list as a `Mission` the file writers take."""
    from uavmon.mission.items import MissionType
    from uavmon.mission.mission import Mission

    items = tuple(dataclasses.replace(item, current=0, mission_type=MissionType.MISSION)
                  for item in items)
    if (mission_type == MissionType.FENCE and "fence" in fmt.carries and items
            and all(item.command == FENCE_VERTEX_INCLUSION for item in items)):
        return Mission(items=(), home=home, fence=tuple((i.x, i.y) for i in items), firmware=firmware)
    return Mission(items=items, home=home, firmware=firmware)


def run(args: argparse.Namespace) -> int:
    from uavmon.atomic import check_output_file
    from uavmon.geo.frame import parse_latlon
    from uavmon.mission.files import format_of, lost_parts, write_mission
    from uavmon.mission.items import MissionType
    from uavmon.mission.mission import Home

    mission_type = mission_type_from(args.mission_type)
    fmt = format_of(args.output, args.format)
    check_output_file(args.output, "--output")
    fallback_home = None
    if args.home is not None:
        fallback_home = Home.from_deg(*parse_latlon(args.home, "--home"))
    options = link_options_from(args)
    kind = MissionType(mission_type).name.lower()
    with connect(options, say) as vehicle:
        progress = ProgressLine(f"downloading the {kind}")
        download = vehicle.download_mission(mission_type, progress=progress)
        progress.finish()
        home = vehicle_home(vehicle, download, wait=fallback_home is None) or fallback_home
        firmware = None
        if "firmware" in fmt.carries:
            firmware = {"ArduPilot": "ardupilot", "PX4": "px4"}.get(vehicle.flavour.name)
        mission = as_mission(download.items, mission_type, home, firmware, fmt)
    write_mission(args.output, mission, fmt.name)
    for part in lost_parts(mission, fmt):
        say(f"note: {fmt.name} cannot carry {part}: not written")
    print(f"wrote {args.output} ({fmt.name}): {len(download.items)} {kind} items from "
          f"{vehicle.description}")
    return 0
