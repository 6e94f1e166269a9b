"""How ArduPlane SITL flies into and round a loiter circle, for each setting and way in.

    ARDUPLANE_SITL=/path/to/arduplane python tools/plane_loiters.py --airspeed 15.2 \
        33:0 33:40 25:40 21:38

Each SETTING:ENTRY boots a fresh SITL (plane.parm, home 0.29,36.90 at 1800 m), sets
WP_LOITER_RAD to SETTING, takes off to 100 m and flies to a waypoint 700 m north of home, then
to a NAV_LOITER_UNLIM 990 m to the north-east of that: straight at its centre (ENTRY 0), or
through a waypoint where the track touches a circle of ENTRY metres round it (accepted at 1 m),
as `uavmon-fly` enters a loiter (`uavmon.fly.loiter_entry`). It prints, per run, the distance
from the centre when the loiter starts, the nearest and farthest in the 60 s from its first
report within 10 m of the settled circle, and the settled circle (median, and range, over
90-150 s of the loiter). docs/fixed_wing.md's table comes from here.
Run it alone (SITL starves on a shared machine).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sitl_mock.ardupilot_sitl import SitlUnavailable, running_sitl
from uavmon.fly.loiter_entry import tangent_entry
from uavmon.geo.frame import LocalFrame
from uavmon.mavlink.params import write_params
from uavmon.mavlink.vehicle import Vehicle
from uavmon.mavlink.wire import mavlink
from uavmon.mission.builder import change_speed_item, positioned_item

HOME = (0.29, 36.90)
ALT_M = 100.0
BEFORE = (0.0, 700.0)  # east, north of home: the waypoint the loiter is flown into from
CENTRE = (700.0, 1400.0)
RELATIVE = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
LOITER_S = 150.0


def fly_one(setting: int, entry_m: float, airspeed: float) -> dict:
    """One SITL run: the loiter's distances from its centre, by seconds since it started."""
    frame = LocalFrame(*HOME)

    def at(command: int, en: tuple[float, float], **params) -> object:
        lat, lon = frame.to_latlon(*en)
        return positioned_item(command, RELATIVE, float(lat), float(lon), ALT_M, **params)

    with running_sitl("plane") as sitl:
        vehicle = Vehicle.connect(sitl.connection, timeout_s=60)
        try:
            write_params(vehicle.link, {"WP_LOITER_RAD": (float(setting), mavlink.MAV_PARAM_TYPE_INT16)},
                         bytewise=False)
            items = [at(mavlink.MAV_CMD_NAV_TAKEOFF, (0.0, 0.0), p1=15.0),
                     change_speed_item(airspeed, airspeed=True),
                     at(mavlink.MAV_CMD_NAV_WAYPOINT, BEFORE)]
            point = tangent_entry(BEFORE, CENTRE, entry_m, True) if entry_m > 0 else None
            if point is not None:
                items.append(at(mavlink.MAV_CMD_NAV_WAYPOINT, point, p2=1.0))
            items.append(at(mavlink.MAV_CMD_NAV_LOITER_UNLIM, CENTRE))
            items = [replace(item, seq=i) for i, item in enumerate(items)]
            loiter = len(items) - 1
            for _ in range(30):  # storage is not ready for a few seconds after boot
                try:
                    vehicle.upload_mission(items)
                    break
                except Exception:
                    time.sleep(2.0)
            vehicle.start_mission(0, arm_timeout_s=180.0)
            samples: list[tuple[float, float]] = []
            started = None
            while started is None or samples[-1][0] - started < LOITER_S:
                time.sleep(0.02)
                state = vehicle.snapshot()
                if state.mission_current != loiter or state.position is None:
                    continue
                east, north = frame.to_en(state.position.lat_deg, state.position.lon_deg)
                now = vehicle.vehicle_time_s
                started = now if started is None else started
                if not samples or samples[-1][0] != now:
                    samples.append((now, math.dist((float(east), float(north)), CENTRE)))
        finally:
            vehicle.close()
    since = [(t - samples[0][0], d) for t, d in samples]
    late = [d for s, d in since if s > 90.0]
    arrived = next(s for s, d in since if d <= statistics.median(late) + 10.0)  # at the circle
    first = [d for s, d in since if arrived <= s < arrived + 60.0]
    return {"setting": setting, "entry_m": entry_m, "start_m": since[0][1], "nearest_m": min(first),
            "farthest_m": max(first), "circle_m": statistics.median(late), "low_m": min(late),
            "high_m": max(late)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="ArduPlane SITL's loiter circles, by setting and way in")
    parser.add_argument("runs", nargs="+", help="SETTING:ENTRY, WP_LOITER_RAD and the entry circle (0: none)")
    parser.add_argument("--airspeed", type=float, default=15.2, help="DO_CHANGE_SPEED airspeed, m/s")
    args = parser.parse_args(argv)
    try:
        runs = [tuple(float(x) for x in spec.split(":")) for spec in args.runs]
    except ValueError:
        print(f"plane_loiters: runs: expected SETTING:ENTRY, got {args.runs}", file=sys.stderr)
        return 2
    print(f"airspeed {args.airspeed:g} m/s\n")
    print("| WP_LOITER_RAD | entry | at the start | 60 s from the circle: nearest, farthest "
          "| settled circle [range] |")
    print("|---:|---|---:|---|---|")
    for setting, entry in runs:
        try:
            r = fly_one(int(setting), entry, args.airspeed)
        except SitlUnavailable as why:
            print(f"plane_loiters: {why}", file=sys.stderr)
            return 2
        way = f"tangent to {entry:g} m" if entry > 0 else "at the centre"
        print(f"| {r['setting']} | {way} | {r['start_m']:.1f} m | {r['nearest_m']:.1f}, "
              f"{r['farthest_m']:.1f} m | {r['circle_m']:.1f} m [{r['low_m']:.1f}, {r['high_m']:.1f}] |",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
