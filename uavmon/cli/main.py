"""`uavmon`: the planner's subcommands. Each lives in its own module under `uavmon.cli`.

A subcommand module has `add_parser(subparsers)`, which registers its parser and sets
`func(args) -> int`. Errors a user can cause are `uavmon.errors.UavmonError`s: printed as one
line, exit status 2 (bad input) or 1 (failed operation), never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence

from uavmon import __version__
from uavmon.errors import EXIT_FAILED, UavmonError
from uavmon.oneline_parser import OneLineParser

# Subcommand modules, in the order `uavmon --help` lists them.
SUBCOMMAND_MODULES: tuple[str, ...] = ("simulate", "sweep", "plot", "tracks", "export", "mission", "vehicle")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="uavmon",
        description="Plan UAV data collection over a wildlife sensor network (Xu et al.) and "
        "turn it into MAVLink missions.",
    )
    parser.add_argument("--version", action="version", version=f"uavmon {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module_name in SUBCOMMAND_MODULES:
        importlib.import_module(f"uavmon.cli.{module_name}").add_parser(sub)
    return parser


def run_command(func: Callable[[argparse.Namespace], int], args: argparse.Namespace, prog: str) -> int:
    """Run a parsed command, turning user-facing errors into one line and an exit status."""
    try:
        return int(func(args) or 0)
    except UavmonError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_FAILED


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return run_command(args.func, args, "uavmon")


if __name__ == "__main__":
    raise SystemExit(main())
