"""`uavmon-fly`: fly the planner over MAVLink while the cluster heads hand over what they sensed.

    uavmon-fly --mock                                  # the default scenario on a mock ArduCopter
    uavmon-fly --mock --autopilot px4 --hours 10 --json out.json
    uavmon-fly --mock --gcs udpout:127.0.0.1:14550     # and watch it in QGroundControl
    uavmon-fly --connect udpin:0.0.0.0:14550 --heads-connect udpin:0.0.0.0:14551

`--mock` starts the mock vehicle (`python -m sitl_mock`, its own process) on free loopback
ports and flies it at `--speedup`; `--connect` flies any MAVLink vehicle. The cluster heads
are simulated (`uavmon.fly.replay_heads`): they hold the scenario's events, built exactly as
`uavmon simulate` builds them, and watch the vehicle's GLOBAL_POSITION_INT, on a companion
link of their own (`--mock`, or `--heads-connect`) or on the ground station's link.

The output is `uavmon simulate`'s table and `--json` object, plus the flight's fields. Ctrl-C
ends the flight cleanly (a second one at once): results so far are written, marked
partial, the mock is stopped (an external vehicle is sent home), exit status 130; a lost
vehicle does the same with exit status 1. A bad option is one line and exit status 2, before
anything starts.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uavmon.cli.link_options import LinkOptions, add_link_arguments, link_options_from
from uavmon.cli.scenario_arguments import add_scenario_arguments
from uavmon.errors import EXIT_FAILED, BadInput, UavmonError
from uavmon.oneline_parser import OneLineParser
from uavmon.option_values import positive_float, positive_int
from uavmon.sim.scenario_options import scenario_options

PROG = "uavmon-fly"
DEFAULT_SPEEDUP = 5000.0
MAX_SPEEDUP = 100_000.0
DEFAULT_PLANNER = "mdp"
HEADS_REPORTS_PER_MARGIN = 8.0  # position reports the heads get within one decision margin
EXIT_INTERRUPTED = 130
MOCK_HOME_ALT_M = 1800.0
MOCK_AUTOPILOTS = ("ardupilot", "px4", "arduplane")  # the mock's flavours (sitl_mock.flavour)
DEFAULT_RECONNECT_TIMEOUT_S = 60.0  # the mock's home altitude AMSL (Nanyuki's plateau)


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog=PROG, description="Fly the planner over MAVLink: the planner decides, the vehicle flies, "
        "the (simulated) cluster heads hand over their animal sightings, the planner learns.")
    v = p.add_argument_group("vehicle")
    v.add_argument("--mock", action="store_true",
                   help="start the mock vehicle and fly it (the first command to try)")
    v.add_argument("--autopilot", default="ardupilot", metavar="NAME",
                   help="the mock's flavour: ardupilot (ArduCopter), px4 or arduplane "
                        "(default: %(default)s)")
    v.add_argument("--speedup", default=None, metavar="K",
                   help=f"the mock's simulated seconds per wall second (default: {DEFAULT_SPEEDUP:g}, less "
                        "when the cells are so small that a decision would get under 20 ms)")
    v.add_argument("--mock-faults", default=None, metavar="SPEC",
                   help="with --mock: relay both of the mock's links through a lossy radio, e.g. "
                        "loss=0.1 or loss=5%%,duplicate=0.01,reorder=0.01,delay=20ms,jitter=5ms")
    v.add_argument("--gcs", action="append", default=None, metavar="CONN",
                   help="with --mock: one more link of the vehicle for a watching ground station, from "
                        "the vehicle's side, e.g. udpout:127.0.0.1:14550 (QGroundControl's port), "
                        "udpin:HOST:PORT, tcpin:HOST:PORT (repeatable; not through --mock-faults)")
    v.add_argument("--heads-connect", default=None, metavar="CONN",
                   help="with --connect: a second link to the vehicle for the cluster heads' position "
                        "reports (default: they listen on the ground station's link)")
    add_link_arguments(p, connect_required=False)
    add_scenario_arguments(p)
    f = p.add_argument_group("flight")
    f.add_argument("--planner", default=DEFAULT_PLANNER, metavar="LIST",
                   help="planner(s) to fly, one after the other: mdp, greedy, tsp, random (default: mdp)")
    f.add_argument("--runs", default="1", metavar="N", help="flights per planner, run k seeded as in "
                   "uavmon simulate (default: 1)")
    f.add_argument("--origin", default=None, metavar="LAT,LON",
                   help="the network's centre (default: near Nanyuki, Kenya)")
    f.add_argument("--alt", default=None, metavar="M", help="flight altitude above home (default: 100)")
    f.add_argument("--alt-limit", default=None, metavar="M",
                   help="refuse to fly higher than this above home (default: 120)")
    f.add_argument("--range", default=None, metavar="M",
                   help="a cluster head's communication range, horizontal metres (default: 50)")
    f.add_argument("--margin", default=None, metavar="S",
                   help="vehicle seconds the UAV stays at a cell after its round ends, for the decision "
                        "(default: from the speedup)")
    f.add_argument("--reconnect-timeout", default=None, metavar="S",
                   help="wall seconds to wait for a lost vehicle to come back before the flight ends "
                        "(default: 60); the flight pauses meanwhile and resumes when it does")
    f.add_argument("--json", default=None, metavar="OUT.json", help="write the results as JSON (atomically)")
    from uavmon.cli.knowledge_option import add_knowledge_argument

    add_knowledge_argument(f)
    f.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


@dataclass(frozen=True)
class FlyPlan:
    """Every option, checked."""

    mock: bool
    autopilot: str
    speedup: float | None
    link: LinkOptions
    heads_connect: object | None
    mock_faults: object | None  # sitl_mock.link_faults.Faults
    scenario: object  # ScenarioOptions
    planners: list[str]
    runs: int
    origin: tuple[float, float]
    alt_m: float
    alt_limit_m: float
    range_m: float
    margin_s: float | None
    reconnect_timeout_s: float
    json_path: Path | None
    quiet: bool
    gcs_links: tuple[str, ...] = ()  # the mock's extra links for watching ground stations
    knowledge: Path | None = None  # --knowledge: memory across missions
    memory: object | None = None  # knowledge_option.Memory, once the grid is known


def plan_from(args: argparse.Namespace) -> FlyPlan:
    """Check every option before anything starts (BadInput names the first bad one)."""
    from uavmon.atomic import check_output_file
    from uavmon.cli.gcs_links import gcs_links
    from uavmon.geo.frame import DEFAULT_ORIGIN, parse_latlon
    from uavmon.mavlink.connstr import parse_connection
    from uavmon.model.params import ModelParams
    from uavmon.planners import parse_planner_list

    if args.mock == (args.connect is not None):
        raise BadInput("give either --mock (fly the mock vehicle) or --connect CONN (fly a vehicle)")
    if args.autopilot not in MOCK_AUTOPILOTS:
        names = f"{', '.join(MOCK_AUTOPILOTS[:-1])} or {MOCK_AUTOPILOTS[-1]}"
        raise BadInput(f"--autopilot: expected {names}, got {args.autopilot!r}")
    if not args.mock and args.speedup is not None:
        raise BadInput("--speedup is for --mock; an external vehicle runs at its own speed (measured)")
    mock_faults = None
    if args.mock_faults is not None:
        if not args.mock:
            raise BadInput("--mock-faults is for --mock; a real vehicle's radio has faults of its own")
        from uavmon.cli.mock_radio import parse_mock_faults

        mock_faults = parse_mock_faults(args.mock_faults)
    if args.mock and args.heads_connect is not None:
        raise BadInput("--heads-connect is for --connect; with --mock the heads get a link of their own")
    watchers = gcs_links(args.gcs, args.mock)
    speedup = None
    if args.mock and args.speedup is not None:
        speedup = positive_float("--speedup", args.speedup)
        if speedup > MAX_SPEEDUP:
            raise BadInput(f"--speedup: at most {MAX_SPEEDUP:g}, got {args.speedup!r}")
    if args.mock:
        args = argparse.Namespace(**{**vars(args), "connect": "udpout:127.0.0.1:1"})  # checked below
    link = link_options_from(args)
    defaults = ModelParams()
    alt = defaults.alt_m if args.alt is None else positive_float("--alt", args.alt)
    alt_limit = (defaults.alt_limit_m if args.alt_limit is None
                 else positive_float("--alt-limit", args.alt_limit))
    if alt > alt_limit:
        raise BadInput(f"--alt: {alt:g} m is above the altitude limit of {alt_limit:g} m (--alt-limit)")
    range_m = defaults.collect_range_m if args.range is None else positive_float("--range", args.range)
    margin = None if args.margin is None else positive_float("--margin", args.margin)
    reconnect = (DEFAULT_RECONNECT_TIMEOUT_S if args.reconnect_timeout is None
                 else positive_float("--reconnect-timeout", args.reconnect_timeout))
    json_path = None if args.json is None else check_output_file(args.json, "--json")
    return FlyPlan(
        mock=args.mock, autopilot=args.autopilot, speedup=speedup, link=link,
        heads_connect=None if args.heads_connect is None else parse_connection(args.heads_connect),
        mock_faults=mock_faults,
        scenario=scenario_options(args), planners=parse_planner_list(args.planner),
        runs=positive_int("--runs", args.runs, maximum=10_000),
        origin=DEFAULT_ORIGIN if args.origin is None else parse_latlon(args.origin),
        alt_m=alt, alt_limit_m=alt_limit, range_m=range_m, margin_s=margin,
        reconnect_timeout_s=reconnect, json_path=json_path,
        quiet=bool(args.quiet), gcs_links=watchers,
        knowledge=_knowledge_path(args))


def _knowledge_path(args: argparse.Namespace) -> Path | None:
    from uavmon.cli.knowledge_option import knowledge_path
    from uavmon.planners import parse_planner_list

    return knowledge_path(args, parse_planner_list(args.planner))


class StopRequest:
    """SIGINT: during a flight, ask the loop to stop cleanly; otherwise (or the second time)
    interrupt at once."""

    def __init__(self) -> None:
        self.requested = False
        self.flying = False

    def __call__(self, signum: int, frame: object) -> None:
        if self.flying and not self.requested:
            self.requested = True
            return
        raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    plan = plan_from(args)
    from uavmon.geo.network import NetworkArea
    from uavmon.sim.scenario_options import build_scenario

    scenario = build_scenario(plan.scenario)
    area = NetworkArea.at(scenario.grid, *plan.origin)
    if plan.range_m >= min(scenario.grid.cell_w, scenario.grid.cell_h) / 2:
        raise BadInput(f"--range: {plan.range_m:g} m reaches past half a cell "
                       f"({min(scenario.grid.cell_w, scenario.grid.cell_h) / 2:g} m); heads would overlap")
    if plan.mock:
        plan = replace(plan, speedup=_mock_speedup(plan, scenario))
    if plan.knowledge is not None:
        from uavmon.cli.knowledge_option import Memory

        plan = replace(plan, memory=Memory.open(plan.knowledge, scenario.grid, plan.origin))
    stop = StopRequest()
    previous = signal.signal(signal.SIGINT, stop)
    try:
        return _fly_all(plan, scenario, area, stop)
    finally:
        signal.signal(signal.SIGINT, previous)


def _mock_speedup(plan: FlyPlan, scenario) -> float:
    """--speedup, or the default capped where decisions would get less than their budget."""
    from uavmon.fly.schedule import LATENCY_BUDGET_WALL_S, fastest_speedup, plan_timing

    if plan.speedup is None:
        return max(1.0, min(DEFAULT_SPEEDUP, round(fastest_speedup(scenario), -1)))
    margin = plan_timing(scenario, plan.speedup, plan.margin_s).margin_s
    wall_ms = 1000.0 * margin / plan.speedup
    if wall_ms < 1000.0 * LATENCY_BUDGET_WALL_S and not plan.quiet:
        print(f"{PROG}: note: at {plan.speedup:g}x a decision has {margin:g} vehicle seconds, "
              f"{wall_ms:.1f} ms of wall time: expect idle time between cells (a lower --speedup, "
              f"or --margin, avoids it)", file=sys.stderr)
    return plan.speedup


def _fly_all(plan: FlyPlan, scenario, area, stop: StopRequest) -> int:
    from uavmon.cli.fly_progress import FlyProgress
    from uavmon.cli.mock_process import MockProcess, MockSpec
    from uavmon.cli.mock_radio import MockRadio
    from uavmon.fly.schedule import plan_timing

    with FlyProgress(enabled=not plan.quiet) as view:
        mock = radio = None
        if plan.mock:
            timing = plan_timing(scenario, plan.speedup, plan.margin_s)
            heads_hz = HEADS_REPORTS_PER_MARGIN / timing.margin_s
            lat, lon = area.home_latlon()
            mock = MockProcess(MockSpec(plan.autopilot, plan.speedup, (lat, lon, MOCK_HOME_ALT_M),
                                        companion_stream_hz=heads_hz * plan.speedup * 1.25 + 10.0,
                                        signing_key=_key_bytes(plan.link.signing_key),
                                        gcs_links=plan.gcs_links, battery=_mock_pack(plan)))
            try:
                radio = MockRadio(mock, plan.mock_faults, plan.scenario.seed)
            except BaseException:
                mock.stop()
                raise
            view.say(f"started the mock {plan.autopilot} vehicle (pid {mock.process.pid}) at "
                     f"{plan.speedup:g}x: ground station link {mock.gcs_address}, cluster heads' link "
                     f"{mock.companion_address}{radio.describe()}{mock.describe_watchers()}")
        try:
            return _fly_vehicle(plan, scenario, area, stop, view, mock, radio)
        finally:
            if radio is not None:
                radio.close()
            if mock is not None:
                mock.stop()


def _fly_vehicle(plan: FlyPlan, scenario, area, stop: StopRequest, view, mock, radio) -> int:
    from uavmon.cli.link_options import connect
    from uavmon.mavlink.connstr import parse_connection

    link = plan.link
    if mock is not None:
        link = replace(link, connection=parse_connection(radio.gcs_connect))
    with connect(link, view.say) as vehicle:
        heads, close_heads = _cluster_heads(plan, scenario, area, vehicle, mock, radio)
        try:
            return _fly_runs(plan, scenario, area, stop, view, vehicle, heads, mock, radio)
        finally:
            close_heads()


def _cluster_heads(plan: FlyPlan, scenario, area, vehicle, mock, radio):
    """The simulated heads, fed by a link of their own or the ground station's; and how to
    stop feeding them."""
    from uavmon.fly.replay_heads import HeadsRadio, ReplayHeads
    from uavmon.fly.schedule import plan_timing

    heads = ReplayHeads.for_scenario(scenario, area.frame, plan.range_m)
    key = _key_bytes(plan.link.signing_key)
    if mock is not None:
        timing = plan_timing(scenario, plan.speedup, plan.margin_s)
        heads_radio = HeadsRadio(heads, radio.heads_connect, HEADS_REPORTS_PER_MARGIN / timing.margin_s,
                                 vehicle.identity.sysid, key)
        return heads, heads_radio.close
    if plan.heads_connect is not None:
        timing = plan_timing(scenario, _measured_speedup(vehicle), plan.margin_s)
        radio = HeadsRadio(heads, plan.heads_connect.pymavlink_device,
                           HEADS_REPORTS_PER_MARGIN / timing.margin_s, vehicle.identity.sysid, key)
        return heads, radio.close

    def from_vehicle(msg) -> None:
        if vehicle.link.from_vehicle(msg):
            heads.feed(msg)

    vehicle.link.add_listener(from_vehicle, types=("GLOBAL_POSITION_INT",))
    return heads, lambda: vehicle.link.remove_listener(from_vehicle)


def _measured_speedup(vehicle, wait_wall_s: float = 2.0) -> float:
    """The external vehicle's speed against the wall clock (1 if it does not show one)."""
    import time

    give_up = time.monotonic() + wait_wall_s
    while vehicle.link.clock.rate() is None and time.monotonic() < give_up:
        time.sleep(0.02)
    return vehicle.link.clock.rate() or 1.0


def _mock_pack(plan: FlyPlan) -> tuple[float, float, float] | None:
    """The mock's battery: the profile's pack and draw (none for the paper's UAV)."""
    vehicle = plan.scenario.vehicle
    return (vehicle.energy_wh, vehicle.cruise_w, vehicle.hold_w) if vehicle.limited else None


def _key_bytes(key) -> bytes | None:
    return None if key is None else bytes(key.secret)


def _fly_runs(plan: FlyPlan, scenario, area, stop: StopRequest, view, vehicle, heads, mock,
              radio) -> int:
    from uavmon.fly.loop import FlightLoop, FlightStopped, FlyOptions
    from uavmon.fly.result import planner_result
    from uavmon.mavlink.errors import VehicleLost
    from uavmon.planners import make_planner
    from uavmon.sim.batch import run_seed
    from uavmon.sim.scenario_options import scenario_parameters

    options = FlyOptions(alt_m=plan.alt_m, margin_s=plan.margin_s, speedup_hint=plan.speedup,
                         reconnect_timeout_s=plan.reconnect_timeout_s, vehicle=plan.scenario.vehicle)
    parameters = scenario_parameters(plan.scenario, scenario) | {
        "runs": plan.runs, "planners": plan.planners, "origin": list(plan.origin), "alt_m": plan.alt_m,
        "alt_limit_m": plan.alt_limit_m, "range_m": plan.range_m}
    records: dict[str, list] = {name: [] for name in plan.planners}
    ended_by = ""
    lost_reason = "the vehicle's heartbeat was lost during the flight"
    for name in plan.planners:
        for k in range(plan.runs):
            view.begin_run(f"{name} run {k + 1}/{plan.runs}", scenario.horizon_s / 3600.0)
            planner = make_planner(name, scenario.params)
            if plan.memory is not None:
                plan.memory.give(planner)
            loop = FlightLoop(vehicle, scenario, area, planner, run_seed(
                plan.scenario.seed, k), heads, options, on_progress=view.update,
                should_stop=lambda: stop.requested, say=view.say)
            stop.flying = True
            try:
                record = loop.fly()
            except FlightStopped:
                record, ended_by = loop.record, "interrupted"
            except VehicleLost as lost:
                record, ended_by, lost_reason = loop.record, "vehicle lost", str(lost)
            finally:
                stop.flying = False
            if ended_by:
                record.ended_by = ended_by
                loop.collect_path()
            records[name].append(record)
            if plan.memory is not None:
                plan.memory.keep(planner)  # what this mission learned, whatever ended it
            view.end_run(_run_summary(record))
            if ended_by:
                break
        if ended_by:
            break
    if ended_by == "interrupted" and mock is None:
        _send_home(vehicle, view)
    info = _vehicle_info(plan, vehicle, mock, radio)
    results = [planner_result(name, recs, scenario, parameters, info)
               for name, recs in records.items() if recs]
    _report(results, parameters, plan)
    if ended_by == "interrupted":
        print(f"{PROG}: interrupted; results so far{_written(plan)} (marked partial)", file=sys.stderr)
        return EXIT_INTERRUPTED
    if ended_by:
        print(f"{PROG}: error: {lost_reason}; results so far{_written(plan)} (marked partial)",
              file=sys.stderr)
        return EXIT_FAILED
    return 0


def _written(plan: FlyPlan) -> str:
    return f" written to {plan.json_path}" if plan.json_path is not None else " printed"


def _run_summary(record) -> str:
    idle = sum(record.idle_s)
    state = "done" if record.complete else record.ended_by or "stopped"
    swaps = ""
    if record.endurance is not None:
        swaps = (f", {record.endurance.flights} flights ({len(record.swaps)} landings for a fresh battery, "
                 f"{record.endurance.ground_s / 60:.0f} min on the ground)")
    return (f"{state}: {len(record.visits)} visits, {record.decisions} decisions{swaps}, idle {idle:.0f} s, "
            f"{record.wall_s:.1f} s wall")


def _send_home(vehicle, view) -> None:
    """An interrupted flight must not leave a real vehicle hovering at its last waypoint."""
    try:
        vehicle.return_to_launch()
        view.say(f"{PROG}: sent the vehicle home (RTL)")
    except UavmonError as exc:
        view.say(f"{PROG}: could not send the vehicle home: {exc}")


def _vehicle_info(plan: FlyPlan, vehicle, mock, radio) -> dict[str, Any]:
    rate = vehicle.link.clock.rate()
    return {
        "radio": None if radio is None else radio.report(),
        "autopilot": vehicle.flavour.name, "vehicle": vehicle.description, "mock": mock is not None,
        "connection": vehicle.link.spec.text,
        "speedup": plan.speedup if plan.speedup is not None else (None if rate is None else round(rate, 1)),
    }


def _report(results: list[dict[str, Any]], parameters: dict[str, Any], plan: FlyPlan) -> None:
    from uavmon.cli.simulate import print_table
    from uavmon.fly.result import json_ready

    flown = [r for r in results if r.get("runs")]
    if flown:
        print_table(flown, parameters | {"runs": max(r["runs"] for r in flown)})
    print_flight_table(results)
    if plan.json_path is not None:
        from uavmon.atomic import write_text

        write_text(plan.json_path, json.dumps(json_ready(results), indent=1, allow_nan=False) + "\n")


def print_flight_table(results: list[dict[str, Any]]) -> None:
    """What flying added: idle time, decisions, uploads, retries, wall time, the autopilot."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    table = Table(title="flight", title_justify="left")
    for column in ("planner", "autopilot", "runs", "idle s (waits)", "decisions", "uploads", "retries",
                   "short visits", "late", "margin s", "cruise m/s", "wall s"):
        table.add_column(escape(column), justify="left" if column in ("planner", "autopilot") else "right")
    for r in results:
        f = r["flight"]
        decisions = "-" if f["decisions"] is None else f"{f['decisions']['mean']:.0f}"
        margin = "-" if f["margin_s"] is None else f"{f['margin_s']:.0f}"
        cruise = "-" if f["cruise_mps"] is None else f"{f['cruise_mps']:.1f}"
        runs = f"{f['runs_completed']}" + (" + partial" if r["partial"] else "")
        cells = (r["planner"], f["autopilot"], runs, f"{f['idle_s']['total']:.0f} ({f['idle_s']['waits']})",
                 decisions, str(f["uploads"]), str(f["retries"]), str(f["short_visits"]),
                 str(f["late_arrivals"]), margin, cruise, f"{f['wall_s']['total']:.1f}")
        table.add_row(*(escape(c) for c in cells))
    Console(width=160).print(table)


def main(argv: Sequence[str] | None = None) -> int:
    from uavmon.cli.main import run_command

    args = build_parser().parse_args(argv)
    return run_command(run, args, PROG)


if __name__ == "__main__":
    raise SystemExit(main())
