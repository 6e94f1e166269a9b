"""Options every command that talks to a vehicle shares, and turning them into a `Vehicle`.

`add_link_arguments(parser)` adds --connect, --timeout, --sysid, --target-system, --tlog,
--signing-key / --signing-key-file, --item-timeout, --retries and --max-retries;
`link_options_from(args)` checks them all (one-line `BadInput`, exit 2) before anything
touches the network, and `connect(options, say)` opens the link and waits for the vehicle.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

from uavmon.errors import BadInput

CONNECT_HELP = ("pymavlink connection string: udpin:0.0.0.0:14550 (listen, the usual GCS side), "
                "udpout:HOST:PORT, tcp:HOST:5760 (SITL), tcpin:HOST:PORT, /dev/ttyUSB0,57600")


def add_link_arguments(parser: argparse.ArgumentParser, *, connect_required: bool = True) -> None:
    g = parser.add_argument_group("vehicle link")
    g.add_argument("--connect", required=connect_required, metavar="CONN", help=CONNECT_HELP)
    g.add_argument("--timeout", default="15", metavar="S",
                   help="seconds to wait for the vehicle's heartbeat (default: %(default)s)")
    g.add_argument("--sysid", default="255", metavar="N",
                   help="our own MAVLink system id (default: %(default)s; component is 190, "
                        "MAV_COMP_ID_MISSIONPLANNER)")
    g.add_argument("--target-system", default=None, metavar="N",
                   help="talk only to the vehicle with this system id (default: the first autopilot heard)")
    g.add_argument("--tlog", default=None, metavar="FILE",
                   help="record the whole MAVLink session, both directions, as a telemetry log")
    g.add_argument("--signing-key", default=None, metavar="HEX",
                   help="MAVLink 2 signing key, 64 hex digits (never logged)")
    g.add_argument("--signing-key-file", default=None, metavar="FILE",
                   help="file holding the signing key (64 hex digits or 32 raw bytes)")
    g.add_argument("--item-timeout", default="0.5", metavar="S",
                   help="seconds to wait for each step of a mission transfer before the link's round "
                        "trip is measured, and the longest wait after (default: %(default)s); resends "
                        "are then timed from the measured round trip (RFC 6298)")
    g.add_argument("--retries", default="5", metavar="N",
                   help="resends per transfer step before giving up on a clean link (default: "
                        "%(default)s); a link measured to lose packets gets more, up to --max-retries")
    g.add_argument("--max-retries", default="30", metavar="N",
                   help="the most resends per transfer step on a lossy link (default: %(default)s)")


@dataclass(frozen=True)
class LinkOptions:
    connection: object  # uavmon.mavlink.connstr.ConnectionSpec
    timeout_s: float
    sysid: int
    target_system: int | None
    tlog: str | None
    signing_key: object | None  # uavmon.mavlink.signing.SigningKey
    item_timeout_s: float
    retries: int
    max_retries: int = 30


def _number(option: str, text: str, kind: type, low: float, high: float):
    try:
        value = kind(text)
    except ValueError:
        what = "a whole number" if kind is int else "a number"
        raise BadInput(f"{option}: expected {what}, got {text!r}") from None
    if not (math.isfinite(value) and low <= value <= high):
        raise BadInput(f"{option}: {text!r} is out of range {low:g}..{high:g}")
    return value


def link_options_from(args: argparse.Namespace) -> LinkOptions:
    """Validate the link options (no network yet)."""
    from uavmon.atomic import check_output_file
    from uavmon.mavlink.connstr import parse_connection
    from uavmon.mavlink.signing import key_from_options

    if args.tlog is not None:
        check_output_file(args.tlog, "--tlog")
    connection = parse_connection(args.connect)
    if connection.scheme == "serial" and connection.device.startswith("/dev/") and \
            not os.path.exists(connection.device):
        raise BadInput(f"--connect: there is no serial device {connection.device!r} "
                       "(is the radio plugged in?)")
    return LinkOptions(
        connection=connection,
        timeout_s=_number("--timeout", args.timeout, float, 0.1, 3600),
        sysid=_number("--sysid", args.sysid, int, 1, 255),
        target_system=None if args.target_system is None else
        _number("--target-system", args.target_system, int, 1, 255),
        tlog=args.tlog,
        signing_key=key_from_options(args.signing_key, args.signing_key_file),
        item_timeout_s=_number("--item-timeout", args.item_timeout, float, 0.01, 60),
        retries=_number("--retries", args.retries, int, 0, 50),
        max_retries=_number("--max-retries", args.max_retries, int, 0, 100),
    )


def connect(options: LinkOptions, say: Callable[[str], None]):
    """Open the link and wait for the vehicle; returns a `uavmon.mavlink.Vehicle`."""
    from uavmon.mavlink import TransferSettings, Vehicle

    say(f"waiting for a vehicle on {options.connection.text} ...")
    vehicle = Vehicle.connect(options.connection, timeout_s=options.timeout_s,
                              source_system=options.sysid, target_system=options.target_system,
                              tlog=options.tlog, signing_key=options.signing_key,
                              transfer=TransferSettings(options.item_timeout_s, options.retries,
                                                        max(options.retries, options.max_retries)))
    say(f"connected to {vehicle.description}")
    return vehicle
