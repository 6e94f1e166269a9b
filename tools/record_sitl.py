"""Record ground-station sessions on ArduPilot SITL as request -> response transcripts.

    flock /work/sitl.lock python tools/record_sitl.py --vehicle copter --session all
    flock /work/sitl.lock python tools/record_sitl.py --vehicle plane --session all

Each session runs on a freshly booted SITL (wiped storage) started from ARDUPILOT_SITL /
ARDUPLANE_SITL, and is written to tests/fixtures/sitl/<vehicle>-<session>.json; the
conformance test replays those files against the mock. The sessions:

- missions: upload and download every file in missions/ (read with uavmon's own readers);
- flow (copter): arm right after boot, GUIDED before a position, wait until armable,
  upload a short mission, GUIDED, AUTO disarmed, arm in AUTO, then GUIDED + arm + takeoff
  + AUTO and the mission to its end (RTL, touchdown, disarm);
- flow (plane): wait until armable, upload one visit as a fixed wing flies it (takeoff, a
  timed loiter, a waypoint, the approach and NAV_LAND), AUTO disarmed, arm in AUTO (it takes
  off), climb, and the mission to its end (touchdown, disarm LAND_DISARMDELAY later);
- edges: an upload right after boot, NAV_LOITER and DO_JUMP items, MISSION_COUNT 0, an
  out-of-sequence item, MISSION_CLEAR_ALL, partial writes, requests beyond the count, an
  upload cancelled half-way and one left to time out.
"""

from __future__ import annotations

import argparse
import datetime
import math
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

from sitl_mock.ardupilot_sitl import HOME, Sitl, SitlFailed, SitlUnavailable, binary_for  # noqa: E402
from sitl_mock.conformance import FORMAT, Session, write_transcript  # noqa: E402
from uavmon.mission.files import read_mission  # noqa: E402
from uavmon.mission.items import MissionItem  # noqa: E402

OUT = REPO / "tests" / "fixtures" / "sitl"
HOME_LAT, HOME_LON, HOME_ALT = (float(v) for v in HOME.split(",")[:3])
NAN = math.nan
REQUESTS = ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"]
# The texts an answer is judged by: the protocol's and the arming/mode checks', not the
# EKF/GPS chatter of a booting vehicle.
MISSION_TEXTS = r"(?i)item|mission|flight plan|upload|timeout"
COMMAND_TEXTS = r"(?i)^(arm|prearm|disarm|mode|flight mode|mission|takeoff|land)|requires|not armable|refused"
FLIGHT_TEXTS = r"(?i)^(mission|reached|land|disarm|rtl|takeoff)"
# ArduPlane's "Reached waypoint #N dist Dm" carries where the controller judged it: not judged.
PLANE_FLIGHT_TEXTS = r"(?i)^(mission|land|disarm|rtl|takeoff|throttle)"
NO_TEXTS = r"(?!)"
COPTER_MODES = {"STABILIZE": 0, "AUTO": 3, "GUIDED": 4, "RTL": 6, "LAND": 9}
PLANE_MODES = {"MANUAL": 0, "AUTO": 10, "RTL": 11, "LOITER": 12, "TAKEOFF": 13, "GUIDED": 15}

Step = dict[str, Any]


# ---- steps -------------------------------------------------------------------------------

def item_fields(item: MissionItem) -> dict[str, Any]:
    return {"seq": item.seq, "frame": item.frame, "command": item.command, "current": item.current,
            "autocontinue": item.autocontinue, "param1": item.param1, "param2": item.param2,
            "param3": item.param3, "param4": item.param4, "x": item.x, "y": item.y, "z": item.z,
            "mission_type": item.mission_type}


def mission_step(step_id: str, kind: str, fields: dict[str, Any], until: list[str] | None = None,
                 window_s: float = 2.0) -> Step:
    step: Step = {"id": step_id, "send": {"type": kind, "fields": fields}, "expect": "mission",
                  "texts": MISSION_TEXTS}
    if until:
        step["until"] = until
    else:
        step["window_s"] = window_s
    return step


def count(step_id: str, n: int) -> Step:
    return mission_step(step_id, "MISSION_COUNT", {"count": n, "mission_type": 0}, REQUESTS)


def item(step_id: str, it: MissionItem) -> Step:
    return mission_step(step_id, "MISSION_ITEM_INT", item_fields(it), REQUESTS)


def ack(step_id: str, result: int, window_s: float = 2.0) -> Step:
    return mission_step(step_id, "MISSION_ACK", {"type": result, "mission_type": 0}, window_s=window_s)


def cancel(step_id: str) -> Step:
    """Our MISSION_ACK OPERATION_CANCELLED mid-upload, then whatever the vehicle says first: a
    vehicle that ignores it re-requests (the firmware after 1 s, the mock sooner), one that
    honours it says nothing. Waiting for the first message, not for a window, keeps the answer
    the same however late a loaded machine lets either of them speak."""
    return mission_step(step_id, "MISSION_ACK", {"type": mavlink.MAV_MISSION_OPERATION_CANCELLED,
                                                 "mission_type": 0}, REQUESTS)


def settle(step_id: str) -> Step:
    """Listen, sending nothing, until any open upload has surely timed out: the firmware's
    8 s, and the mock's at least 3 wall seconds (6 s of window), whatever the speedup (so the next step
    starts from the same state on both, at any load)."""
    return {"id": step_id, "send": None, "expect": "mission", "window_s": 40.0, "min_wall_s": 6.0,
            "texts": MISSION_TEXTS}


def upload(prefix: str, items: list[MissionItem]) -> list[Step]:
    return [count(f"{prefix}/count", len(items))] + [item(f"{prefix}/item {i.seq}", i) for i in items]


def download(prefix: str, n: int) -> list[Step]:
    """The list, `n` items by MISSION_REQUEST_INT, then our ACK: n is what we expect to be
    there; the recorded MISSION_COUNT says what was."""
    steps = [mission_step(f"{prefix}/list", "MISSION_REQUEST_LIST", {"mission_type": 0},
                          ["MISSION_COUNT", "MISSION_ACK"])]
    steps += [mission_step(f"{prefix}/get {s}", "MISSION_REQUEST_INT", {"seq": s, "mission_type": 0},
                           ["MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"]) for s in range(n)]
    steps.append(ack(f"{prefix}/ack", mavlink.MAV_MISSION_ACCEPTED, window_s=0.5))
    return steps


def command(step_id: str, cmd: int, *params: float, texts: str = COMMAND_TEXTS) -> Step:
    p = [*params, *([0.0] * (7 - len(params)))]
    fields = {"command": cmd, "confirmation": 0, **{f"param{i + 1}": v for i, v in enumerate(p)}}
    return {"id": step_id, "send": {"type": "COMMAND_LONG", "fields": fields}, "expect": "command",
            "texts": texts}


def set_mode(step_id: str, modes: dict[str, int], name: str) -> Step:
    return command(step_id, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                   modes[name])


def arm(step_id: str) -> Step:
    return command(step_id, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)


def wait(step_id: str, until: str, timeout_s: float, texts: str = NO_TEXTS, **extra: Any) -> Step:
    """timeout_s in vehicle seconds; texts not judged by default (a booting vehicle's periodic
    PreArm reports fall in or out of a wait by timing alone)."""
    return {"id": step_id, "send": None, "expect": "wait", "until": until, "timeout_s": timeout_s,
            "texts": texts, **extra}


# ---- missions ----------------------------------------------------------------------------

def home_item() -> MissionItem:
    return MissionItem(0, 0, 16, x=round(HOME_LAT * 1e7), y=round(HOME_LON * 1e7), z=HOME_ALT)


def wire(items: list[MissionItem]) -> list[MissionItem]:
    """ArduPilot's numbering: home at 0, the flight items after it."""
    return [home_item()] + [replace(i, seq=k + 1, current=0) for k, i in enumerate(items)]


def near(north_m: float, east_m: float) -> tuple[int, int]:
    lat = HOME_LAT + north_m / 111_320.0
    lon = HOME_LON + east_m / (111_320.0 * math.cos(math.radians(HOME_LAT)))
    return round(lat * 1e7), round(lon * 1e7)


def nav(command_id: int, north_m: float, east_m: float, alt: float = 20.0, frame: int = 3,
        params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)) -> MissionItem:
    x, y = near(north_m, east_m)
    return MissionItem(0, frame, command_id, *params, x=x, y=y, z=alt)


def short_flight() -> list[MissionItem]:
    """Takeoff, two waypoints 150 m out (NaN yaw and a hold radius, as uavmon sends them), RTL."""
    return wire([nav(22, 0, 0, params=(0, 2.0, 0, NAN)), nav(16, 150, 0, frame=6, params=(0, 2.0, 0, NAN)),
                 nav(16, 150, 100, params=(0, 2.0, 0, NAN)),
                 MissionItem(0, 2, 20)])


def plane_visit() -> list[MissionItem]:
    """One visit as a fixed wing flies it: takeoff to 40 m (param1 the minimum pitch), a 30-s
    loiter round a point 400 m north, a waypoint, the approach from 300 m south of home and
    NAV_LAND on home (SITL's runway heading is north)."""
    return wire([nav(22, 0, 0, alt=40.0, params=(15, 0, 0, NAN)),
                 nav(19, 400, 0, alt=40.0, params=(30, 0, 0, 0)), nav(16, 400, 400, alt=40.0),
                 nav(16, -300, 0, alt=25.0), nav(21, 0, 0, alt=0.0)])


def loiter_mission() -> list[MissionItem]:
    return wire([nav(22, 0, 0), nav(17, 100, 0), nav(18, 100, 100, params=(2, 0, 30, 0)),
                 nav(19, 0, 100, params=(30, 0, 0, 0)), MissionItem(0, 2, 177, 2, 3),
                 MissionItem(0, 2, 178, 1, 8, -1), MissionItem(0, 2, 20)])


def plain(n: int) -> list[MissionItem]:
    """Takeoff and n-2 waypoints after home (n items in all with home)."""
    return wire([nav(22, 0, 0)] + [nav(16, 50 * k, 30 * k) for k in range(1, n - 1)])


# ---- sessions ----------------------------------------------------------------------------

def missions_session(vehicle: str) -> list[Step]:
    steps = [wait("ready", "armable", 300)]
    for path in sorted((REPO / "missions").iterdir()):
        if path.name == "README.md" or path.name.endswith(".md"):
            continue
        items = wire(list(read_mission(path).items))
        steps += upload(f"{path.name}/upload", items)
        steps += download(f"{path.name}/download", len(items))
    return steps


def plane_flow_session() -> list[Step]:
    flight = plane_visit()
    return [
        wait("wait armable", "armable", 300),
        *upload("flow/upload", flight),
        *download("flow/download", len(flight)),
        set_mode("flight/auto disarmed", PLANE_MODES, "AUTO"),
        arm("flight/arm in auto"),
        wait("flight/climb", "altitude", 120, alt_m=30.0),
        wait("flight/to the end", "disarmed", 900, texts=PLANE_FLIGHT_TEXTS,
             progress_since="flight/arm in auto"),
    ]


def flow_session(vehicle: str) -> list[Step]:
    if vehicle == "plane":
        return plane_flow_session()
    modes = COPTER_MODES
    flight = short_flight()
    return [
        arm("boot/arm"),
        set_mode("boot/guided", modes, "GUIDED"),
        wait("wait armable", "armable", 300),
        *upload("flow/upload", flight),
        *download("flow/download", len(flight)),
        set_mode("ground/guided", modes, "GUIDED"),
        set_mode("ground/auto disarmed", modes, "AUTO"),
        arm("ground/arm in auto"),
        set_mode("takeoff/guided", modes, "GUIDED"),
        arm("takeoff/arm"),
        command("takeoff/takeoff", mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, 0, 0, 20),
        wait("takeoff/climb", "altitude", 120, alt_m=15.0),
        set_mode("takeoff/auto", modes, "AUTO"),
        wait("mission/to the end", "disarmed", 900, texts=FLIGHT_TEXTS, progress_since="takeoff/auto"),
    ]


def either_count(steps: list[Step], vehicle: str) -> list[Step]:
    """ArduPlane re-saves home while disarmed: an empty list counts 0 or 1 by timing alone."""
    if vehicle == "plane":
        for step in steps:
            if step["id"] in ("empty/download/list", "clear/download/list"):
                step["either"] = {"answer.messages[0].count": [0, 1]}
    return steps


def edges_session(vehicle: str) -> list[Step]:
    return either_count(_edges_steps(), vehicle)


def _edges_steps() -> list[Step]:
    loiter, five, four = loiter_mission(), plain(5), plain(4)
    return [
        count("boot/count", 3),
        cancel("boot/cancel"),
        settle("boot/settle"),
        wait("ready", "armable", 300),
        *upload("loiter/upload", loiter),
        *download("loiter/download", len(loiter)),
        count("empty/count 0", 0),
        *download("empty/download", 1),
        count("order/count", 3),
        item("order/item 0", plain(3)[0]),
        item("order/item 2 early", plain(3)[2]),
        item("order/item 1", plain(3)[1]),
        item("order/item 2", plain(3)[2]),
        *download("order/download", 3),
        mission_step("clear/clear all", "MISSION_CLEAR_ALL", {"mission_type": 0}, ["MISSION_ACK"]),
        *download("clear/download", 1),
        *upload("partial/base", five),
        mission_step("partial/write 2-3", "MISSION_WRITE_PARTIAL_LIST",
                     {"start_index": 2, "end_index": 3, "mission_type": 0}, REQUESTS),
        item("partial/item 2", replace(nav(16, 400, 0, alt=30), seq=2)),
        item("partial/item 3", replace(nav(16, 400, 200, alt=30), seq=3)),
        mission_step("partial/write beyond", "MISSION_WRITE_PARTIAL_LIST",
                     {"start_index": 7, "end_index": 9, "mission_type": 0}, REQUESTS),
        *download("partial/download", 5),
        mission_step("beyond/request int", "MISSION_REQUEST_INT", {"seq": 8, "mission_type": 0},
                     ["MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"]),
        mission_step("beyond/request", "MISSION_REQUEST", {"seq": 8, "mission_type": 0},
                     ["MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"]),
        *upload("cancel/base", four),
        count("cancel/count", 5),
        item("cancel/item 0", five[0]),
        item("cancel/item 1", five[1]),
        cancel("cancel/cancel"),
        item("cancel/item 2 after", five[2]),
        settle("cancel/settle"),
        *download("cancel/download", 4),
        count("timeout/count", 3),
        mission_step("timeout/item 0", "MISSION_ITEM_INT", item_fields(four[0]), window_s=12.0),
        settle("timeout/settle"),
        *download("timeout/download", 4),
    ]


SESSIONS: dict[str, Callable[[str], list[Step]]] = {
    "missions": missions_session, "flow": flow_session, "edges": edges_session}
FLOW_VEHICLES = {"copter", "plane"}  # each flies its own way (flow_session)


def firmware_name(texts: list[str]) -> str | None:
    return next((t for t in texts if t.startswith(("ArduCopter V", "ArduPlane V"))), None)


def record(vehicle: str, session_name: str, connection: str, speedup: float,
           on_step: Callable[[Step], None] | None = None) -> dict[str, Any]:
    steps = SESSIONS[session_name](vehicle)
    session = Session.open(connection, speedup, heartbeat_timeout_s=60.0)
    try:
        version = session.firmware()
        recorded = []
        for step in steps:
            step = {**step, "answer": session.run(step)}
            recorded.append(step)
            if on_step is not None:
                on_step(step)
    finally:
        session.close()
    return {"format": FORMAT, "session": f"{vehicle}-{session_name}", "vehicle": vehicle,
            "firmware": " ".join(filter(None, (firmware_name(session.texts_seen), version))) or None,
            "speedup": speedup, "home": HOME,
            "recorded": datetime.date.today().isoformat(),
            "how": f"tools/record_sitl.py --vehicle {vehicle} --session {session_name} --speedup {speedup:g}",
            "steps": recorded}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicle", choices=["copter", "plane"], default="copter")
    p.add_argument("--session", default="all", help="comma list of: " + ", ".join(SESSIONS) + " (or all)")
    p.add_argument("--speedup", type=float, default=10.0)
    p.add_argument("--out", type=Path, default=OUT)
    p.add_argument("--verbose", action="store_true", help="print each step's answer")
    args = p.parse_args(argv)
    names = list(SESSIONS) if args.session == "all" else [s.strip() for s in args.session.split(",")]
    unknown = [n for n in names if n not in SESSIONS]
    if unknown:
        print(f"record_sitl: error: unknown session {unknown[0]!r} (known: {', '.join(SESSIONS)})",
              file=sys.stderr)
        return 2
    if args.vehicle not in FLOW_VEHICLES and "flow" in names:
        print(f"record_sitl: note: no flow session for the {args.vehicle} (a copter's takeoff); skipped",
              file=sys.stderr)
        names = [n for n in names if n != "flow"]
    kind = args.vehicle
    try:
        binary = binary_for(kind)
    except SitlUnavailable as exc:
        print(f"record_sitl: error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)

    def show(step: Step) -> None:
        if args.verbose:
            print(f"  {step['id']}: {step['answer']}", file=sys.stderr)

    for name in names:
        try:
            with Sitl(kind, binary, speedup=args.speedup) as sitl:
                transcript = record(kind, name, sitl.connection, args.speedup, show)
                sitl.check()
        except (SitlFailed, ConnectionError) as exc:
            print(f"record_sitl: error: {name}: {exc}", file=sys.stderr)
            return 1
        path = args.out / f"{transcript['session']}.json"
        write_transcript(path, transcript)
        print(f"{path.relative_to(REPO) if path.is_relative_to(REPO) else path}: "
              f"{len(transcript['steps'])} steps, {transcript['firmware']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
