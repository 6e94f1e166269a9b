"""A tlog cut down to the messages a reader needs, so a long recorded flight fits in the repo.

    python tools/trim_tlog.py FLIGHT.tlog OUT.tlog.gz [--types HEARTBEAT,MISSION_CURRENT,...]
        [--param WP_LOITER_RAD]

Keeps every message of the given types (default: what `tools/plane_holds.py` reads, and the
ground station's writes), and PARAM_VALUEs of the named parameters, with their tlog
timestamps, gzip-compressed when OUT ends in .gz. pymavlink reads the result as any tlog
(decompressed): `tests/test_plane_recorded.py` reads the ArduPlane SITL hour this way.
"""

from __future__ import annotations

import argparse
import gzip
import os
import struct
import sys
import tempfile
from pathlib import Path

from pymavlink import mavutil

HOLD_TYPES = ("HEARTBEAT", "MISSION_CURRENT", "MISSION_ITEM_INT", "GLOBAL_POSITION_INT", "MISSION_COUNT",
              "MISSION_ACK", "MISSION_WRITE_PARTIAL_LIST", "COMMAND_LONG", "COMMAND_ACK", "STATUSTEXT")


def trimmed(source: Path, types: set[str], params: set[str]) -> bytes:
    log = mavutil.mavlink_connection(str(source))
    out = bytearray()
    while (msg := log.recv_match()) is not None:
        kind = msg.get_type()
        if kind == "PARAM_VALUE":
            if msg.param_id not in params:
                continue
        elif kind not in types:
            continue
        out += struct.pack(">Q", round(msg._timestamp * 1e6)) + msg.get_msgbuf()
    return bytes(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="a tlog cut down to the messages a reader needs")
    parser.add_argument("source", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--types", default=",".join(HOLD_TYPES))
    parser.add_argument("--param", action="append", default=["WP_LOITER_RAD"])
    args = parser.parse_args(argv)
    if not args.source.is_file():
        print(f"trim_tlog: {args.source}: no such file", file=sys.stderr)
        return 2
    data = trimmed(args.source, set(args.types.split(",")), set(args.param))
    if args.out.suffix == ".gz":
        data = gzip.compress(data, mtime=0)
    fd, tmp = tempfile.mkstemp(dir=args.out.parent, prefix=args.out.name + ".")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(tmp, 0o644)
    os.replace(tmp, args.out)
    print(f"{args.out}: {len(data):,} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
