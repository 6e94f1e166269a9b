"""`uavmon mission ACTION`: a group of actions on mission files and vehicles.

Each action is a module `uavmon.cli.<name>` with `add_parser(subparsers)` setting `func`;
add one by appending its module name to MISSION_ACTIONS (the ground-station side adds
`mission_upload` and `mission_download`).
"""

from __future__ import annotations

import argparse
import importlib

MISSION_ACTIONS: list[str] = ["mission_show", "mission_convert", "mission_upload", "mission_download"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "mission", help="show, convert (and send or fetch) mission files",
        description="Mission files: .waypoints (QGC WPL 110), QGroundControl .plan, .geojson, .kml; "
                    "the format is chosen by the file's extension.")
    actions = parser.add_subparsers(dest="mission_action", metavar="ACTION", required=True)
    for name in MISSION_ACTIONS:
        importlib.import_module(f"uavmon.cli.{name}").add_parser(actions)
