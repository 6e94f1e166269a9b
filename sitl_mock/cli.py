"""`python -m sitl_mock`: run one mock vehicle until Ctrl-C or SIGTERM.

Bad options end with one line on stderr and exit status 2; the line printed on start says
where the vehicle listens, so a script can wait for it before starting its ground station.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
from collections.abc import Callable, Sequence

from sitl_mock.battery import parse_pack
from sitl_mock.flavour import FLAVOURS
from sitl_mock.vehicle import DEFAULT_HOME, MockVehicle, Timing
from uavmon.errors import BadInput, UavmonError
from uavmon.geo.frame import parse_latlon
from uavmon.mavlink.signing import key_from_options
from uavmon.oneline_parser import OneLineParser

PROG = "sitl_mock"


def parse_home(text: str) -> tuple[float, float, float]:
    """LAT,LON,ALT: the position through uavmon's own parser, then metres AMSL."""
    if text.count(",") != 2:
        raise BadInput(f"--home: expected LAT,LON,ALT (degrees, degrees, metres AMSL), got {text!r}")
    latlon, alt_text = text.rsplit(",", 1)
    lat, lon = parse_latlon(latlon, option="--home")
    try:
        alt = float(alt_text)
    except ValueError:
        raise BadInput(f"--home: altitude must be a number of metres, got {alt_text.strip()!r}") from None
    if not (math.isfinite(alt) and -500 <= alt <= 10_000):
        raise BadInput(f"--home: altitude {alt_text.strip()} m is outside [-500, 10000]")
    return lat, lon, alt


def parse_fence(text: str) -> list[tuple[float, float]]:
    """`LAT,LON;LAT,LON;LAT,LON`: vertices of an inclusion polygon."""
    vertices = [parse_latlon(part, option="--fence") for part in text.split(";") if part.strip()]
    if len(vertices) < 3:
        raise BadInput(f"--fence: a polygon needs 3 or more LAT,LON vertices, got {len(vertices)}")
    return vertices


def _number_type(option: str, convert: Callable[[str], float], accept: Callable[[float], bool],
                 expected: str, wanted: str):
    """An argparse type: `convert`, then `accept` (a one-line error naming what is wanted)."""
    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not accept(value):
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return value
    parse.__name__ = option
    return parse


def positive_float(option: str):
    return _number_type(option, float, lambda v: math.isfinite(v) and v > 0, "a number", "a positive number")


def positive_int(option: str):
    return _number_type(option, int, lambda v: v >= 1, "a whole number", "a whole number >= 1")


def non_negative_float(option: str):
    return _number_type(option, float, lambda v: math.isfinite(v) and v >= 0, "a number", "a number >= 0")


def sysid_type(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer 1..255, got {text!r}") from None
    if not 1 <= value <= 255:
        raise argparse.ArgumentTypeError(f"expected an integer 1..255, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog=PROG, description="A MAVLink mock vehicle (ArduCopter or PX4 multicopter, "
                      "ArduPlane fixed wing) that QGroundControl, MAVProxy and MAVSDK can fly.")
    p.add_argument("--link", action="append", metavar="CONN",
                   help="pymavlink connection string: udpin:HOST:PORT, udpout:HOST:PORT, tcpin:HOST:PORT, "
                        "tcp:HOST:PORT (repeatable; default udpout:127.0.0.1:14550, where a GCS listens)")
    p.add_argument("--autopilot", choices=sorted(FLAVOURS), default="px4")
    p.add_argument("--speedup", type=positive_float("speedup"), default=1.0,
                   help="simulated seconds per wall second (default 1)")
    p.add_argument("--home", default=None, metavar="LAT,LON,ALT",
                   help="home position, degrees and metres AMSL "
                        f"(default {DEFAULT_HOME[0]},{DEFAULT_HOME[1]},{DEFAULT_HOME[2]:g})")
    p.add_argument("--sysid", type=sysid_type, default=1)
    keys = p.add_mutually_exclusive_group()
    keys.add_argument("--signing-key", metavar="HEX", help="MAVLink 2 signing key, 64 hex digits")
    keys.add_argument("--signing-key-file", metavar="FILE",
                      help="file holding the key: 64 hex digits on its first line, or 32 raw bytes")
    p.add_argument("--mission-store", metavar="FILE",
                   help="keep mission, fence and rally in FILE across restarts")
    p.add_argument("--fence", metavar="LAT,LON;LAT,LON;...",
                   help="an inclusion polygon (3+ vertices): mission items outside it are refused")
    p.add_argument("--alt-limit", type=positive_float("alt-limit"), metavar="M",
                   help="refuse mission items higher than M metres above home")
    p.add_argument("--truncating-upload", action="store_true",
                   help="ArduPilot only: overwrite the mission in place during an upload, as real "
                        "ArduPilot does (default: keep the old mission until an upload completes)")
    p.add_argument("--no-gcs-failsafe", action="store_true", help="do not RTL/hold when the GCS goes quiet")
    p.add_argument("--max-stream-hz", type=positive_float("max-stream-hz"), default=Timing.max_stream_hz,
                   help="wall-clock cap per telemetry stream (default %(default)g)")
    p.add_argument("--companion-link", action="append", metavar="CONN", default=[],
                   help="a link for an onboard companion computer (or the simulated cluster heads) "
                        "whose streams are capped at --companion-stream-hz instead (repeatable)")
    p.add_argument("--companion-stream-hz", type=positive_float("companion-stream-hz"), default=1000.0,
                   help="wall-clock cap per stream on companion links (default %(default)g)")
    p.add_argument("--ready-s", type=non_negative_float("ready-s"), default=None, metavar="S",
                   help="vehicle seconds after boot until the EKF has a position and the pre-arm "
                        "checks pass (default: 10; ArduCopter SITL takes 41, and its earlier boot "
                        "stages scale with this)")
    p.add_argument("--boot-on-connect", action="store_true",
                   help="as SITL: do not boot (the clock stays at 0) until a ground station connects "
                        "to the first link")
    p.add_argument("--boot-s", type=non_negative_float("boot-s"), default=None, metavar="S",
                   help="ArduPilot: vehicle seconds until the boot is done ('ArduPilot Ready'); "
                        "before it arming is refused and uploads get NO_SPACE (default: scaled "
                        "from --ready-s, at most the firmware's 2.5)")
    p.add_argument("--battery", default=None, metavar="WH,CRUISE_W,HOLD_W",
                   help="simulate a pack of WH watt-hours drained at CRUISE_W flying and HOLD_W hovering "
                        "(SYS_STATUS, BATTERY_STATUS, the low-battery failsafe; default: it never drains)")
    p.add_argument("--power-cut-after-write", type=positive_int("power-cut-after-write"), default=None,
                   metavar="N", help="a fault for recovery tests: lose power (the process exits) right "
                                     "after storing the N-th mission write, before its ACK goes out")
    p.add_argument("--verbose", action="store_true", help="print the vehicle's STATUSTEXT lines")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except UavmonError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        return 0


def run(args: argparse.Namespace) -> int:
    home = parse_home(args.home) if args.home else DEFAULT_HOME
    key = key_from_options(args.signing_key, args.signing_key_file)
    links = args.link or ["udpout:127.0.0.1:14550"]
    fence = parse_fence(args.fence) if args.fence else None
    pack = parse_pack(args.battery) if args.battery is not None else None

    def on_text(text: str) -> None:
        print(f"{PROG}: {text}", file=sys.stderr, flush=True)

    vehicle = MockVehicle(links=links, autopilot=args.autopilot, speedup=args.speedup, home=home,
                          sysid=args.sysid, signing_key=key, fence=fence, alt_limit_m=args.alt_limit,
                          mission_store=args.mission_store, truncating_upload=args.truncating_upload,
                          gcs_failsafe=not args.no_gcs_failsafe, prearm_s=args.ready_s,
                          boot_s=args.boot_s, boot_on_connect=args.boot_on_connect,
                          timing=Timing(max_stream_hz=args.max_stream_hz),
                          on_text=on_text if args.verbose else None, battery=pack,
                          power_cut_after_write=args.power_cut_after_write)
    for companion in args.companion_link:
        vehicle.add_link(companion, max_stream_hz=args.companion_stream_hz)
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    with vehicle:
        extras = [f"speedup {args.speedup:g}x"]
        if key is not None:
            extras.append("signing on")
        if args.mission_store:
            extras.append(f"mission store {args.mission_store}")
        print(f"{PROG}: {args.autopilot} vehicle sysid {args.sysid} on {', '.join(vehicle.addresses)} "
              f"({', '.join(extras)})", flush=True)
        while not stop.wait(0.5):
            if vehicle.loop_error is not None:
                print(f"{PROG}: error: vehicle loop stopped: {vehicle.loop_error}", file=sys.stderr)
                return 1
            if vehicle.powered_off:
                print(f"{PROG}: power cut after storing mission write {vehicle.writes_stored}, "
                      f"before its ACK", file=sys.stderr)
                return 0
    return 0
