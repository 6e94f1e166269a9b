"""A fixed wing's holds as its tlog shows them: where it circled each NAV_LOITER_TIME.

    python tools/plane_holds.py FLIGHT.tlog --range 70 [--json FLY.json]

prints the holds' figures as markdown (docs/fixed_wing.md's table comes from here), and with
the flight's JSON its events and VoI, and the holds from the flight's epoch on (before it the
loop measures and trims the start cell's circle, `uavmon.fly.hold_circle`).

A hold is a stretch of the flight in AUTO with the vehicle's MISSION_CURRENT on a
NAV_LOITER_TIME item, from the first GLOBAL_POSITION_INT within `range_m` of the item's
point (before that it is still on its way) until the vehicle moves on or leaves AUTO. For
each: how far from the point it flew at most, and how far round it the bearing from the
point turned. The items are the MISSION_ITEM_INTs in the log (the ground station's writes
and the vehicle's read-back), the latest for each seq.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pymavlink import mavutil

from uavmon.geo.frame import LocalFrame

WAYPOINT, LOITER_TIME = 16, 19
ARDUPLANE_AUTO = 10


@dataclass
class Hold:
    seq: int
    lat_deg: float
    lon_deg: float
    t0_s: float  # vehicle time (time_boot_ms / 1000) of the first sample within range
    t1_s: float
    max_m: float  # the farthest from the point
    swept_deg: float  # how far the bearing from the point turned, summed
    distances_m: list[float] = field(default_factory=list)  # every sample's, in order

    @property
    def median_m(self) -> float:
        """The circle it settled on (most of a hold is on it)."""
        return statistics.median(self.distances_m) if self.distances_m else 0.0

    @property
    def duration_s(self) -> float:
        return self.t1_s - self.t0_s


def hold_problems(holds: list[Hold], range_m: float, circle_s: float) -> list[str]:
    """What is wrong with the holds of a flight: one outside `range_m`, or one at least
    `circle_s` long (a full circle's time) whose bearing did not go all the way round."""
    problems = [f"hold at seq {h.seq}: {h.max_m:.1f} m from the centre, outside {range_m:g} m"
                for h in holds if h.max_m > range_m]
    problems += [f"hold at seq {h.seq}: {h.duration_s:.0f} s but only {h.swept_deg:.0f} deg round"
                 for h in holds if h.duration_s >= circle_s and h.swept_deg < 360.0]
    return problems


def holds_in(tlog: Path, range_m: float, vehicle_sysid: int = 1,
             from_boot_ms: float | None = None) -> list[Hold]:
    """Every hold of the flight in `tlog` (see the module docstring); with `from_boot_ms` (the
    flight's epoch, `epoch_boot_ms` in its JSON), only what the vehicle flew from then on: the
    start cell's circle is measured and trimmed before it."""
    log = mavutil.mavlink_connection(str(tlog))
    items: dict[int, tuple[int, float, float]] = {}
    current: int | None = None
    auto = False
    holds: list[Hold] = []
    open_hold: Hold | None = None
    last_bearing: float | None = None
    while True:
        msg = log.recv_match(type=["MISSION_ITEM_INT", "MISSION_CURRENT", "HEARTBEAT", "GLOBAL_POSITION_INT"])
        if msg is None:
            break
        kind = msg.get_type()
        if kind == "MISSION_ITEM_INT":
            items[msg.seq] = (msg.command, msg.x / 1e7, msg.y / 1e7)
            continue
        if msg.get_srcSystem() != vehicle_sysid:
            continue
        if kind == "HEARTBEAT" and msg.type != mavutil.mavlink.MAV_TYPE_GCS:
            auto = msg.custom_mode == ARDUPLANE_AUTO
        elif kind == "MISSION_CURRENT":
            current = msg.seq
        if kind in ("HEARTBEAT", "MISSION_CURRENT") and open_hold is not None \
                and (not auto or current != open_hold.seq):
            holds.append(open_hold)
            open_hold, last_bearing = None, None
        if kind != "GLOBAL_POSITION_INT" or not auto or current not in items:
            continue
        if from_boot_ms is not None and msg.time_boot_ms < from_boot_ms:
            continue
        command, lat, lon = items[current]
        if command != LOITER_TIME:
            continue
        east, north = LocalFrame(lat, lon).to_en(msg.lat / 1e7, msg.lon / 1e7)
        distance = math.hypot(float(east), float(north))
        t = msg.time_boot_ms / 1000.0
        if open_hold is None:
            if distance > range_m:
                continue  # still on its way
            open_hold = Hold(current, lat, lon, t, t, 0.0, 0.0)
        bearing = math.degrees(math.atan2(float(east), float(north)))
        if last_bearing is not None:
            open_hold.swept_deg += abs(math.remainder(bearing - last_bearing, 360.0))
        last_bearing = bearing
        open_hold.t1_s = t
        open_hold.max_m = max(open_hold.max_m, distance)
        open_hold.distances_m.append(distance)
    if open_hold is not None:
        holds.append(open_hold)
    return holds


@dataclass(frozen=True)
class Entry:
    """A waypoint the ground station wrote just before a NAV_LOITER_TIME: how far from the
    loiter's point it is, and its acceptance radius (param2)."""

    seq: int
    from_centre_m: float
    accept_m: float


def entries_in(tlog: Path, gcs_sysid: int = 255) -> list[Entry]:
    """Every loiter entry (`uavmon.fly.loiter_entry`) in the ground station's writes, the latest
    item for each seq."""
    log = mavutil.mavlink_connection(str(tlog))
    items = {}
    while (msg := log.recv_match(type="MISSION_ITEM_INT")) is not None:
        if msg.get_srcSystem() == gcs_sysid:
            items[msg.seq] = msg
    entries = []
    for seq in sorted(items):
        entry, loiter = items[seq], items.get(seq + 1)
        if entry.command != WAYPOINT or loiter is None or loiter.command != LOITER_TIME:
            continue
        east, north = LocalFrame(loiter.x / 1e7, loiter.y / 1e7).to_en(entry.x / 1e7, entry.y / 1e7)
        entries.append(Entry(seq, math.hypot(float(east), float(north)), entry.param2))
    return entries


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="a fixed wing's holds from its tlog")
    parser.add_argument("tlog", type=Path)
    parser.add_argument("--range", type=float, default=50.0, help="the heads' range, m")
    parser.add_argument("--json", type=Path, default=None, help="the flight's uavmon-fly --json")
    args = parser.parse_args(argv)
    epoch_ms = None
    if args.json is not None:
        (result,) = json.loads(args.json.read_text())
        epoch_ms = (result["flight"].get("epoch_boot_ms") or [None])[0]
    holds = holds_in(args.tlog, args.range, from_boot_ms=epoch_ms)
    if not holds:
        print("no holds in the log")
        return 1
    round_ = [h for h in holds if h.swept_deg >= 360.0]
    longest = max(holds, key=lambda h: h.duration_s)
    settled = statistics.median(h.median_m for h in round_) if round_ else math.nan
    print("| holds | farthest from the centre | holds once round or more | their circle (median distance) "
          "| the longest | its sweep |")
    print("|---|---|---|---|---|---|")
    print(f"| {len(holds)} | {max(h.max_m for h in holds):.1f} m | {len(round_)} | {settled:.1f} m "
          f"| {longest.duration_s:.0f} s | {longest.swept_deg:.0f} deg |")
    if args.json is not None:
        (result,) = json.loads(args.json.read_text())
        events = result["flight"]["events"][0]
        print(f"\nevents {result['events_collected']['mean']:g}, VoI {result['voi_total']['mean']:.2f}, "
              f"lost {events['lost']}, counted twice {events['counted_twice']}, "
              f"wall {result['flight']['wall_s']['per_run'][0]:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
