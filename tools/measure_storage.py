"""Measure what an autopilot stores of each mission item: upload one, download it back.

    python tools/measure_storage.py --connect tcp:127.0.0.1:5770 --out tests/fixtures/storage/arducopter.json

Against a live vehicle (ArduCopter or ArduPlane SITL, started with `-w` so storage is empty),
each probe item below (every command uavmon or its mission files use, and the neighbours they
may grow into, with distinctive params: NaN, fractions, negatives, values too large for the
firmware's fields, frames 0, 2, 3, 5, 6 and 11) is uploaded alone after a home item, with
MISSION_ITEM_INT, and read back with MISSION_REQUEST_INT. The fixture lists {sent, stored}
for each accepted item and {sent, result} for each refused one; `tests/test_storage_model.py`
checks `uavmon.mavlink.storage.stored_form` against it, so the model is measured.

The ground station here is bare pymavlink (no uavmon transfer code): only the one codec is
shared, for MISSION_ITEM_INT, which carries every field unchanged. `current` is recorded as
0: it is a download-time flag (ArduPilot sets it from the item being flown), not storage.
No probe puts a value beyond int32 into a field the firmware stores as an integer: SITL
traps the conversion ("Floating point exception - aborting", seen with a hold of 1e10 s).
Non-finite floats are written as the strings "NaN", "Infinity", "-Infinity" (strict JSON).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from uavmon.mavlink.codec import ACCEPTED, NO_SPACE, item_from_message, item_message, result_name
from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.items import MissionItem

NAN = math.nan
LAT, LON = 2_905_000, 369_005_000  # near the SITL home used here (0.29, 36.90)
STEP_TIMEOUT_S = 3.0

# (command, frame, params, x, y, z): one probe item each.
PROBES: list[tuple[int, int, tuple[float, float, float, float], int, int, float]] = [
    (16, 6, (12.7, 2.0, 0.0, NAN), LAT, LON, 100.004),
    (16, 3, (-5.0, 300.6, -7.5, 370.0), LAT + 1, LON - 1, 25.678),
    (16, 0, (70000.0, 3.9, 260.0, -90.0), -LAT, -LON, 1850.129),
    (16, 2, (65536.7, 0.4, 255.9, 45.0), LAT, LON, -3.333),
    (16, 5, (0.4, 255.9, 1.5, 45.0), LAT, LON, 0.005),
    (16, 11, (3.0, 0.0, 0.0, NAN), LAT, LON, 50.0),
    (16, 6, (1.0, NAN, 0.0, 0.0), LAT, LON, 10.0),
    (16, 1, (0.0, 0.0, 0.0, 0.0), LAT, LON, 10.0),
    (17, 6, (9.0, 9.0, -75.5, NAN), LAT, LON, 30.0),
    (17, 3, (0.0, 0.0, 70000.0, 2.0), LAT, LON, 30.0),
    (18, 6, (0.5, 0.0, 400.0, 1.0), LAT, LON, 30.0),
    (18, 6, (3.7, 5.0, -30.2, 0.0), LAT, LON, 30.0),
    (18, 3, (300.0, 0.0, 80.0, -1.0), LAT, LON, 30.0),
    (19, 6, (33.9, 4.0, -1.0, 1.0), LAT, LON, 30.0),
    (19, 3, (-1.0, 0.0, 5.0, 0.0), LAT, LON, 30.0),
    (20, 2, (1.0, 2.0, 3.0, 4.0), 0, 0, 0.0),
    (20, 6, (0.0, 0.0, 0.0, 0.0), LAT, LON, 40.0),
    (21, 6, (15.5, 2.0, 3.0, NAN), LAT, LON, 0.0),
    (21, 3, (0.0, 0.0, 0.0, -10.0), LAT, LON, 0.0),
    (21, 0, (-4.0, 0.0, 0.0, 0.0), LAT, LON, 1800.0),
    (22, 6, (15.9, 2.0, 0.0, NAN), LAT, LON, 20.0),
    (22, 3, (-3.0, 1.0, 1.0, 45.0), 0, 0, 12.34),
    (30, 3, (1.0, 0.0, 0.0, 0.0), LAT, LON, 50.0),
    (31, 6, (1.0, -55.5, 0.0, 1.0), LAT, LON, 60.0),
    (82, 6, (4.2, 1.0, 1.0, 1.0), LAT, LON, 30.0),
    (112, 2, (7.25, 1.0, 1.0, 1.0), 0, 0, 0.0),
    (115, 2, (90.5, 20.25, -1.0, 1.0), 0, 0, 0.0),
    (177, 2, (1.0, -1.0, 0.0, 0.0), 0, 0, 0.0),
    (177, 0, (1.9, 70000.0, 5.0, 6.0), 1234, 5678, 9.0),
    (177, 2, (0.0, 1.0, 0.0, 0.0), 0, 0, 0.0),
    (177, 2, (2.0, 1.0, 0.0, 0.0), 0, 0, 0.0),
    (178, 2, (1.0, 16.666666, -1.0, 0.0), 0, 0, 0.0),
    (178, 6, (2.7, 12.5, 55.5, 9.0), LAT, LON, 30.0),
    (178, 2, (1.0, NAN, -1.0, 0.0), 0, 0, 0.0),
    (181, 2, (1.0, 1.0, 0.0, 0.0), 0, 0, 0.0),
    (183, 2, (9.6, 1500.7, 0.0, 0.0), 0, 0, 0.0),
    (183, 2, (300.0, -5.0, 0.0, 0.0), 0, 0, 0.0),
    (189, 6, (1.0, 2.0, 3.0, 4.0), LAT, LON, 70.0),
    (189, 2, (0.0, 0.0, 0.0, 0.0), LAT, LON, 0.0),
    (195, 6, (1.0, 0.0, 0.0, 0.0), LAT, LON, 5.0),
    (201, 6, (3.0, 1.0, 1.0, 1.0), LAT, LON, 5.0),
    (206, 2, (25.5, 1.0, 1.0, 0.0), 0, 0, 0.0),
]


def probe_items() -> list[MissionItem]:
    return [MissionItem(1, frame, command, *params, x=x, y=y, z=z)
            for command, frame, params, x, y, z in PROBES]


def _json_value(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    return value


def item_record(item: MissionItem) -> dict[str, object]:
    return {k: _json_value(v) for k, v in asdict(item).items()}


class Probe:
    """A bare ground station on one connection to the vehicle."""

    def __init__(self, connect: str) -> None:
        self.conn = mavutil.mavlink_connection(connect, source_system=255, source_component=190,
                                               dialect="ardupilotmega", autoreconnect=False)
        beat = self.conn.wait_heartbeat(timeout=30)
        if beat is None:
            raise RuntimeError(f"no HEARTBEAT from {connect} within 30 s")
        self.autopilot, self.mav_type = beat.autopilot, beat.type
        self.target = (self.conn.target_system, self.conn.target_component)
        self.texts: list[str] = []

    def recv(self, types: tuple[str, ...], timeout: float = STEP_TIMEOUT_S):
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type=[*types, "STATUSTEXT"], blocking=True, timeout=left)
            if msg is None:
                return None
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
                if "STATUSTEXT" not in types:
                    continue
            return msg
        return None

    def firmware(self) -> str:
        self.conn.mav.command_long_send(*self.target, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        msg = self.recv(("AUTOPILOT_VERSION",))
        if msg is None:
            return "unknown"
        v = msg.flight_sw_version
        git = bytes(msg.flight_custom_version).rstrip(b"\0").decode(errors="replace")
        return f"{v >> 24}.{(v >> 16) & 0xFF}.{(v >> 8) & 0xFF} ({git})"

    def upload(self, items: list[MissionItem]) -> int:
        """Upload `items` (seq 0..n-1); the MAV_MISSION_RESULT of the final ACK."""
        self.conn.mav.mission_count_send(*self.target, len(items), 0)
        while True:
            msg = self.recv(("MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"))
            if msg is None:
                raise RuntimeError("the vehicle stopped answering during an upload")
            if msg.get_type() == "MISSION_ACK":
                return msg.type
            self.conn.mav.send(item_message(items[msg.seq], *self.target))

    def download(self, seq: int) -> MissionItem:
        self.conn.mav.mission_request_list_send(*self.target, 0)
        count = self.recv(("MISSION_COUNT",))
        if count is None or count.count <= seq:
            raise RuntimeError(f"no MISSION_COUNT above {seq} after the upload")
        got = []
        for n in range(count.count):  # in order from 0, as PX4 requires
            self.conn.mav.mission_request_int_send(*self.target, n, 0)
            msg = self.recv(("MISSION_ITEM_INT",))
            if msg is None or msg.seq != n:
                raise RuntimeError(f"no MISSION_ITEM_INT {n}")
            got.append(item_from_message(msg))
        self.conn.mav.mission_ack_send(*self.target, ACCEPTED, 0)
        return got[seq]

    def upload_when_ready(self, items: list[MissionItem], wait_s: float) -> int:
        """Right after boot ArduPilot refuses with NO_SPACE ("Only 0 items are supported")
        until its storage is ready: try again until `wait_s` has passed."""
        deadline = time.monotonic() + wait_s
        while True:
            result = self.upload(items)
            if result != NO_SPACE or time.monotonic() > deadline:
                return result
            time.sleep(1.0)


def measure(probe: Probe, wait_s: float) -> dict[str, object]:
    home = MissionItem(0, 0, mavlink.MAV_CMD_NAV_WAYPOINT)
    pairs: list[dict[str, object]] = []
    refused: list[dict[str, object]] = []
    for sent in probe_items():
        result = probe.upload_when_ready([home, sent], wait_s)
        if result != ACCEPTED:
            refused.append({"sent": item_record(sent), "result": result_name(result)})
            continue
        stored = replace(probe.download(1), current=0)
        pairs.append({"sent": item_record(sent), "stored": item_record(stored)})
    return {"firmware": probe.firmware(), "autopilot": probe.autopilot,
            "mav_type": probe.mav_type, "pairs": pairs, "refused": refused}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", required=True, help="e.g. tcp:127.0.0.1:5770")
    parser.add_argument("--out", required=True, help="fixture JSON to write")
    parser.add_argument("--wait-ready", type=float, default=120.0,
                        help="seconds to retry an upload refused NO_SPACE after boot")
    args = parser.parse_args(argv)
    try:
        probe = Probe(args.connect)
    except ValueError as exc:
        print(f"error: --connect {args.connect}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: cannot connect to {args.connect}: {exc}", file=sys.stderr)
        return 1
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    try:
        doc = measure(probe, args.wait_ready)
    except RuntimeError as exc:
        print(f"error: {exc} (the vehicle said: {'; '.join(probe.texts[-3:]) or 'nothing'})",
              file=sys.stderr)
        return 1
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    print(f"{out}: {len(doc['pairs'])} items stored, {len(doc['refused'])} refused "
          f"({doc['firmware']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
