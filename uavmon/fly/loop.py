"""The closed loop: the planner decides, the vehicle flies, the heads hand over, the planner learns.

One flight, exactly the offline run of `uavmon.sim.engine` (same visits, same clock, same
seeds), on a real vehicle:

1. Upload [takeoff, cruise speed, the start cell] and start the mission (arming when the
   vehicle is ready). Once it holds over the start cell, the flight's epoch t = 0 is set a
   moment ahead and the cluster heads start their trace there.
2. Visit k ends at its round's end V_k. The head's offer from a position report at or after
   V_k completes it: the visit takes the events up to V_k (acknowledged, so the head drops
   them), the planner learns, decides the next cell, and that waypoint goes on board while
   the vehicle still holds, before the margin h after V_k runs out (`schedule`).
   ArduPilot's waypoints get the hold that ends at V + h, computed from the vehicle's
   observed arrival (ArduCopter, which restarts the held waypoint on every write, gets it
   rewritten with what is left until V + h, and sent on if that write landed late);
   PX4 leaves when the upload is complete (`rolling`).
3. A leg whose arrival would fall after the horizon is flown (it is in the path) but collects
   nothing; at the horizon the vehicle returns to launch and lands.

What can go wrong is measured, not hidden: *idle* time (vehicle seconds the vehicle waited at
a waypoint beyond its hold because the next one was not on board), *short* visits (the
vehicle left before a report at or after V_k reached the heads: the visit takes what was
offered until then, the rest stays in the head), a late arrival (the visit moves to the end
of the round the vehicle really got there in, as offline it would have taken more rounds).

Each event the heads hand over has an id; the loop counts each id once (an offer repeated or
late repeats some), so what the heads handed over and what the flight counted can be compared.

When the link fails (the heartbeat lost, a step timing out), the flight pauses and waits for
the vehicle (`recovery`): back and still on its mission, it goes on where it was; rebooted,
or sent home or landed by its GCS-loss failsafe, it is put back on track from `LoopState`
(takeoff, cruise speed, the waypoint it was flying to or was about to get). A vehicle that
does not come back within `reconnect_timeout_s` ends the flight with `VehicleLost`.

The loop runs in the caller's thread; offers come from the heads' thread through a
condition variable. It stops cleanly between steps when `should_stop()` turns true;
everything done so far stays in the record.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from uavmon.errors import OperationFailed
from uavmon.fly.battery import (
    FAILSAFE_PARAMS,
    BatteryReport,
    FlightBattery,
    failsafe_conflict,
    path_energy_wh,
)
from uavmon.fly.handover import EventId, Handover, HandoverSource
from uavmon.fly.hold_circle import HoldCircle
from uavmon.fly.items import FlightItems
from uavmon.fly.link_budget import WRITE_ROUND_TRIPS, decision_budget_wall_s
from uavmon.fly.path import FlightClock, PathRecorder
from uavmon.fly.preflight import Preflight
from uavmon.fly.records import FlightProgress, FlightRecord
from uavmon.fly.recovery import LinkRecovery
from uavmon.fly.rolling import LONG_HOLD_S, RollingMission
from uavmon.fly.schedule import LATENCY_BUDGET_WALL_S, plan_timing
from uavmon.geo.frame import LocalFrame
from uavmon.geo.network import NetworkArea
from uavmon.mavlink.errors import (
    CommandRejected,
    LinkTimeout,
    MissionTransferFailed,
    ModeUnavailable,
    VehicleLost,
)
from uavmon.mavlink.flavour import FlightMode
from uavmon.mavlink.params import read_params
from uavmon.mission.items import MissionItem
from uavmon.model.grid import START_CELL
from uavmon.model.vehicle import UNLIMITED, VehicleProfile, builtin
from uavmon.model.voi import voi
from uavmon.planners.base import LAND, Planner, PlansOwnReturns, Visit, tell_mission_end
from uavmon.sim.endurance import HOME_CELL
from uavmon.sim.scenario import Scenario

START_INDEX = 2  # [takeoff, speed, start cell]
MISSION_STATE_COMPLETE = 5
WAKE_WALL_S = 0.01  # the loop looks at the clock at least this often
EPOCH_LEAD_MARGINS = 0.25  # t = 0 is set this many margins after the vehicle holds at the start
LATE_TOLERANCE_S = 1.0  # an arrival this little after V is not late (whole-second holds)
SHORT_VISIT_FRACTION = 0.8  # of the margin: when a visit without a report after V closes
SEND_ON_MARGINS = 0.5  # a restarted hold ending later than this after its beat is cut short
TAKEOFF_TIMEOUT_S = 1800.0  # vehicle seconds from mission start to holding at the start cell
LANDING_TIMEOUT_S = 4 * 3600.0
POSITION_TIMEOUT_S = 30.0
ARM_TIMEOUT_S = 120.0  # vehicle seconds for the pre-arm checks to pass after the EKF has position
RATE_WAIT_WALL_S = 2.0  # how long to let the vehicle's clock show its speedup
STALL_CHECK_WALL_S = 0.5  # while waiting for an arrival, the longest between checks that it still flies
STALL_CHECK_ROUND_TRIPS = 4  # ...and at least once per this many of the link's round-trip timeouts
CLIMB_MPS_ASSUMED = 1.0  # before the first take-off is measured, a climb at this rate
# A circling vehicle holds this much of its circle's radius outside it and is still holding:
# ArduPlane's L1 controller flies ~11 % outside (107 m for a 96-m circle on SITL).
CIRCLE_SLACK = 0.25


class FlightStopped(Exception):
    """`should_stop()` said so (Ctrl-C): the flight ended early on purpose."""


@dataclass(frozen=True)
class FlyOptions:
    """How the loop flies (the scenario says what)."""

    alt_m: float = 100.0
    accept_radius_m: float = 2.0  # waypoint acceptance radius (param2; ArduPilot keeps its own)
    margin_s: float | None = None  # the decision margin h; None: from the speedup
    speedup_hint: float | None = None  # the vehicle's speedup if known (the mock's)
    max_items: int = 649
    return_home: bool = True
    reconnect_timeout_s: float = 60.0  # wall seconds to wait for a lost vehicle to come back
    vehicle: VehicleProfile = field(default_factory=lambda: builtin(UNLIMITED))  # its battery, if any


@dataclass
class LoopState:
    """Where the flight stands between visits: the next visit's cell and round, and what the
    schedule knows about the vehicle's way there. Everything else lives on the vehicle (the
    mission, `RollingMission.on_board`) or in the record; so a flight can carry on from here
    after a pause (see `FlightLoop._recover`)."""

    cell: int = START_CELL
    rounds: int = 0  # the next visit ends at rounds x round_s (flight seconds)
    reached_by_leg: bool = False  # the vehicle flies a leg to `cell` (not the start, not a stay)
    departed_ms: float = 0.0  # when it left for `cell` (time_boot_ms, estimated)
    item_start_ms: float | None = None  # when `cell`'s waypoint began, if known (a stay's start)
    hold_kept_s: float = 0.0  # the hold `cell`'s waypoint has on board
    final: bool = False  # `cell` is the leg past the horizon


@dataclass(frozen=True)
class Decision:
    """A visit's outcome not yet on board: where to, and the schedule of that leg."""

    target: int
    next_rounds: int
    final: bool
    hold_s: float
    hold_end_ms: float  # when the current waypoint's hold ends (idle is measured from it)
    leave_ms: float
    swap: bool = False  # the leg to `target` waits for a fresh battery: home first


class FlightLoop:
    """One flight of `planner` over `scenario` on `vehicle` (see the module docstring)."""

    def __init__(self, vehicle, scenario: Scenario, area: NetworkArea, planner: Planner,
                 rng: np.random.Generator, source: HandoverSource, options: FlyOptions = FlyOptions(),
                 on_progress: Callable[[FlightProgress], None] | None = None,
                 should_stop: Callable[[], bool] | None = None,
                 say: Callable[[str], None] | None = None) -> None:
        self.vehicle = vehicle
        self.scenario = scenario
        self.area = area
        self.planner = planner
        self.rng = rng
        self.source = source
        self.options = options
        self.on_progress = on_progress
        self.should_stop = should_stop or (lambda: False)
        self.state = LoopState()
        self.clock = FlightClock(vehicle.link, options.speedup_hint)
        self.path = PathRecorder(vehicle.link, area.frame)
        self.record = FlightRecord(planner.name)
        self.items = FlightItems(area, options.alt_m, options.accept_radius_m,
                                 vehicle.flavour.storage_kind, vehicle.flavour.holds_by_circling)
        self._offers: dict[int, Handover] = {}
        self._counted: set[EventId] = set()
        self._offer_cond = threading.Condition()
        self._voi = 0.0
        self._events = 0
        self._last_progress_wall = -math.inf
        self.rolling: RollingMission | None = None
        self._open_hold = False  # the waypoint on board holds until the loop sends the vehicle on
        self.recovery = LinkRecovery(vehicle, options.reconnect_timeout_s, self.should_stop, FlightStopped)
        self.preflight = Preflight(vehicle, say, self._idle_wait)
        self.battery = FlightBattery(options.vehicle, scenario) if options.vehicle.limited else None
        self.steers = self.battery is not None and isinstance(planner, PlansOwnReturns)
        self._battery_reset_at_s = -math.inf  # reports from before a swap's reset are the old pack's
        self._climb_s = options.alt_m / CLIMB_MPS_ASSUMED  # a take-off's climb, as the first one took
        self._swap_takeoff_s = 0.0  # the longest a swap's take-off took, upload to holding, and a margin
        self.circle = HoldCircle(vehicle, options.vehicle.loiter_radius_m)  # the circle flown

    # ---- the flight -------------------------------------------------------------------

    def fly(self) -> FlightRecord:
        """Fly the whole scenario. An exception (`FlightStopped`, `VehicleLost` after the
        reconnect timeout, a refusal) ends it early; `record` then holds everything so far
        (`collect_path` adds the path flown)."""
        started = time.monotonic()
        try:
            self._fly()
            self.record.complete = True
        finally:
            self.record.wall_s = time.monotonic() - started
            self._battery_record()
            self.record.handed_over = self.source.handed_over()
            self.source.stop()
            self.path.close()
            self.recovery.close()
        return self.record

    def _fly(self) -> None:
        self._guarded(self._take_off)
        while not self._visit():
            pass
        self._guarded(self._finish_at_horizon)

    def _take_off(self) -> None:
        """Upload the first list, fly to the start cell, set t = 0 and start the heads."""
        scenario, options, clock = self.scenario, self.options, self.clock
        home = self._home_latlon()
        timing = plan_timing(scenario, clock.speedup, options.margin_s, self._decision_budget_wall_s())
        self.record.timing = timing
        cruise = self.vehicle.flavour.cruise_setting(timing.cruise_mps, self._flight_amsl_m())
        speed = self.items.speed(cruise)
        self.rolling = RollingMission(self.vehicle, clock, speed, options.max_items)
        takeoff = self.items.takeoff(*home)
        start_wp = self.items.waypoint(START_CELL, LONG_HOLD_S)
        east, north = self.area.frame.to_en(*home)
        start_x, start_y = scenario.grid.centres[START_CELL]
        to_start_s = math.hypot(float(east) - start_x, float(north) - start_y) / timing.cruise_mps
        self._check_failsafe()
        self.circle.set_before_flight(self._flight_amsl_m())
        self.planner.reset(scenario.grid, START_CELL, self.rng)
        tell_mission_end(self.planner, scenario.horizon_s)  # as offline: a planner may plan for it
        if self.steers:
            self.planner.set_vehicle(self.battery.energy)  # type: ignore[attr-defined]
        self.preflight.upload_when_storage_ready(
            lambda: self.rolling.begin([takeoff, speed, start_wp], START_INDEX))
        self._open_hold = self.rolling.appends
        self._leave_return_modes()
        if self.battery is not None and not self.vehicle.telemetry.armed:
            self._fresh_battery()  # each flight starts on a full pack, as the plan's does
        self.vehicle.start_mission(arm_timeout_s=ARM_TIMEOUT_S, on_wait=self.preflight.say)
        armed_s = self.vehicle.link.clock.now_s()
        takeoff_s = TAKEOFF_TIMEOUT_S + 2 * to_start_s
        self._wait_vehicle(lambda: self._holding_at(START_CELL, START_INDEX), takeoff_s,
                           "the vehicle to take off and hold over the start cell")
        self._climb_s = self.vehicle.link.clock.now_s() - armed_s - to_start_s
        self.circle.trim(tuple(scenario.grid.centres[START_CELL]), timing.cruise_mps, self.path,
                         clock.boot_ms_now, self._wait_vehicle)
        self.record.loiter_circle = self.circle.record()
        warning = self.circle.outside(scenario.params.collect_range_m, timing.cruise_mps)
        if warning:
            self.preflight.say(warning)
        if self.battery is not None:
            self.battery.took_off_in(self._climb_s)
        clock.set_epoch(round(clock.boot_ms_now() + EPOCH_LEAD_MARGINS * timing.margin_s * 1000.0))
        self.record.epoch_boot_ms = clock.epoch_boot_ms
        self.state = LoopState(departed_ms=float(clock.epoch_boot_ms))
        self.source.start(clock.epoch_boot_ms, self._on_offer)
        if self.battery is not None:
            self._wait_vehicle(lambda: clock.now_s() >= 0.0, TAKEOFF_TIMEOUT_S, "the flight's start")
            self.battery.start_flight(self._battery_report(), clock.to_boot_ms(0.0))

    def _visit(self) -> bool:
        """One visit: collect, learn, decide, the next waypoint on board. True after the last
        (or when the vehicle, put back on track after trouble, got there after the horizon)."""
        while True:
            try:
                decision = self._visit_and_decide()
                break
            except Exception as trouble:
                if not self._recover(trouble, self.state.cell):
                    # Back on track towards `cell`: the visit happens when it gets there.
                    self.state = replace(self.state, reached_by_leg=True,
                                         departed_ms=self.clock.boot_ms_now(), item_start_ms=None)
        while decision is not None and decision.swap:
            decision = self._swap(decision)
        if decision is None:
            return True
        while True:
            try:
                self._write(decision)
                return decision.final
            except Exception as trouble:
                if not self._recover(trouble, decision.target):
                    # Back on track with the target as its waypoint: it flies there from wherever.
                    self.record.idle_s.append(max(0.0, (self.clock.boot_ms_now() - decision.hold_end_ms)
                                                  / 1000.0))
                    self.state = LoopState(cell=decision.target, rounds=decision.next_rounds,
                                           reached_by_leg=True, departed_ms=self.clock.boot_ms_now(),
                                           hold_kept_s=LONG_HOLD_S, final=decision.final)
                    return decision.final
                # on track: the same write again (the same item at the same index changes nothing)

    def _visit_and_decide(self) -> Decision | None:
        """Arrive (if it flew a leg), collect, learn, decide. None if it got there after the
        horizon (so late, after trouble, that as offline the visit collects nothing)."""
        timing, state = self.record.timing, self.state
        cell = state.cell
        if state.reached_by_leg:
            state.item_start_ms = self._observe_arrival(cell, state.departed_ms,
                                                        timing.round_end_s(state.rounds))
            state.rounds = self._visit_rounds(state.rounds, state.item_start_ms)
            if state.rounds > timing.n_rounds:
                return None
        visit_s = timing.round_end_s(state.rounds)
        visit = self._collect(cell, visit_s)
        self.planner.learn(visit)
        self._count(visit)
        return self._decision(self._decide(cell, visit_s))

    def _decide(self, cell: int, visit_s: float) -> int:
        """The planner's next cell (or `LAND`, from a planner that plans its own returns)."""
        self.record.decisions += 1
        if self.steers:
            left = self.battery.left_for_decision(self._battery_view()[0])
            target = self.planner.decide_on_battery(cell, visit_s, left,  # type: ignore[attr-defined]
                                                    self.battery.heading)
            if target == LAND:
                return LAND
        else:
            target = self.planner.decide(cell, visit_s)
        return self._checked(target)

    def _decision(self, target: int) -> Decision:
        """The schedule of the leg from the state's cell to `target`; or, when the battery
        cannot fly it and still get home with the reserve, a swap first."""
        timing, clock, state = self.record.timing, self.clock, self.state
        cell = state.cell
        visit_s = timing.round_end_s(state.rounds)
        hold_end_ms = clock.to_boot_ms(visit_s + timing.margin_s)
        timed_hold = self.rolling.appends and state.item_start_ms is not None and not self._open_hold
        leg_rounds = timing.legs[cell][target]
        if self.battery is not None:
            excess, charge = self._battery_view()
            if target == LAND or self.battery.must_return(cell, target, excess, charge):
                self._check_reach_on_report(cell, target)
                held_ms = state.item_start_ms + state.hold_kept_s * 1000.0 if timed_hold else hold_end_ms
                return Decision(target, state.rounds, False, 0.0, held_ms, clock.boot_ms_now(), swap=True)
            # On a battery the simulator counts a fixed wing's turn onto the leg in its rounds.
            leg_rounds = self.battery.fly_leg(cell, target)
        next_rounds = state.rounds + leg_rounds
        final = next_rounds > timing.n_rounds
        # The vehicle leaves `cell` when its hold ends (ArduPilot, after the start), or as soon
        # as the next waypoint is on board (PX4; ArduPilot at the start and after a recovery,
        # whose holds are open-ended): about now.
        leave_ms = clock.boot_ms_now()
        if timed_hold:
            # Idle is measured against the hold the vehicle really has: the one on board
            # (ArduPilot's whole seconds, from its observed arrival), or, for a vehicle that
            # starts it again when the list changes, the rest of it until the beat V + h that
            # the write gives it (`_rest_of_hold`): the beat, however late the vehicle came.
            flavour = self.vehicle.flavour
            if not (flavour.restarts_current_on_change or flavour.returns_at_list_end):
                hold_end_ms = state.item_start_ms + state.hold_kept_s * 1000.0
            leave_ms = max(leave_ms, hold_end_ms)
        arrive_ms = leave_ms + 1000.0 * timing.leg_s(float(self.scenario.grid.distances[cell][target]))
        next_end_ms = clock.to_boot_ms(timing.round_end_s(next_rounds) + timing.margin_s)
        if not self.rolling.appends:
            hold_s = LONG_HOLD_S
        elif final:
            hold_s = 0.0
        else:
            hold_s = float(max(0, math.ceil((next_end_ms - arrive_ms) / 1000.0 - 1e-6)))
        return Decision(target, next_rounds, final, hold_s, hold_end_ms, leave_ms)

    def _write(self, decision: Decision) -> None:
        """The decided waypoint on board after the current one; the state moves on to it."""
        state = self.state
        rest = self._rest_of_hold(decision)
        # A vehicle that flies home when its list ends gets a loiter on every leg but the last,
        # a late one too (no hold left by the plan): it is sent on at the beat.
        sends_on = self.vehicle.flavour.returns_at_list_end and self.rolling.appends and not decision.final
        slack_s = self.record.timing.round_s if sends_on else 0.0
        visit = self.items.visit(state.cell, decision.target, decision.hold_s + slack_s,
                                 self.circle.radius_m, self.circle.clockwise)
        written = self.rolling.advance(visit, decision.hold_end_ms, rest)
        if rest is not None:
            self._send_on_if_late(rest.param1, decision.hold_end_ms, written.first_index)
        elif self.vehicle.flavour.returns_at_list_end and not self._open_hold:
            self._send_on_at_beat(decision.hold_end_ms, written.first_index)
        self._after_write(written, decision.hold_end_ms, first=self._open_hold)
        self._open_hold = False
        self._progress(force=False)
        stay = decision.target == state.cell
        self.state = LoopState(cell=decision.target, rounds=decision.next_rounds, reached_by_leg=not stay,
                               departed_ms=decision.leave_ms,
                               item_start_ms=decision.leave_ms if stay else None,
                               hold_kept_s=decision.hold_s, final=decision.final)

    # ---- trouble on the link ------------------------------------------------------------

    def _guarded(self, step: Callable[[], None]) -> None:
        """Run `step` until it gets through, recovering from link trouble in between (the
        takeoff before the flight's epoch, and the end after its horizon, are run again)."""
        while True:
            try:
                step()
                return
            except Exception as trouble:
                self._recover(trouble, None)

    def _recover(self, trouble: Exception, cell: int | None) -> bool:
        """Pause until the vehicle is back, then go on in place (True) or, if it is no longer
        flying the loop's mission, put it back on track towards `cell` (False). Anything
        that is not link trouble, or a vehicle that does not come back, ends the flight."""
        recovery = self.recovery
        if isinstance(trouble, FlightStopped) or not recovery.is_trouble(trouble):
            raise trouble
        flight_s = self.clock.now_s() if self.clock.epoch_boot_ms is not None else None
        self.source.suspend()
        try:
            back = recovery.wait_back(trouble, flight_s)
            if back.lost_s == 0.0:
                return True  # the vehicle never went: try the step again
            rolling = self.rolling
            resumed = recovery.on_track(back, rolling.on_board if rolling else [],
                                        rolling.in_flight if rolling else None)
            if back.last_write_landed and rolling is not None:
                rolling.write_landed()  # its ACK was lost, not the write: tried again, it is not sent
            if resumed:
                return True
            if cell is not None:
                self._reseat(cell)
            return False
        finally:
            self.source.resume(self.vehicle.link.clock.boot_offset_ms)
            self.record.recoveries = [r.as_dict() for r in recovery.records]

    def _reseat(self, cell: int) -> None:
        """[takeoff, cruise speed, `cell` with an open hold] from where the vehicle is (on the
        ground after a reboot or a failsafe landing, or in the air after a failsafe RTL)."""
        self._start_from_here(cell)
        self.record.reseats += 1

    def _start_from_here(self, cell: int) -> None:
        """Upload [takeoff where it is, cruise speed, `cell` with an open hold] and fly it
        (arming first, with `preflight`'s waits, when it is on the ground)."""
        state = self.vehicle.snapshot()
        spot = state.position or state.home
        lat, lon = (spot.lat_deg, spot.lon_deg) if spot is not None else self.area.centre_latlon(cell)
        self.preflight.upload_when_storage_ready(lambda: self.rolling.begin(
            [self.items.takeoff(lat, lon), self.rolling.speed_item, self.items.waypoint(cell, LONG_HOLD_S)],
            START_INDEX))
        self._leave_return_modes()
        # On the ground after a plane's LAND the mission is still in its landing sequence, and
        # ArduPlane arms only for a mission that goes on with a takeoff: send it there.
        on_ground = not self.vehicle.telemetry.armed
        from_takeoff = 0 if on_ground and self.vehicle.flavour.lands_into_landing_sequence else None
        self.vehicle.start_mission(from_takeoff, arm_timeout_s=ARM_TIMEOUT_S, on_wait=self.preflight.say)
        self._open_hold = self.rolling.appends
        self.record.writes = self.rolling.writes

    # ---- battery swaps ------------------------------------------------------------------

    def _swap(self, decision: Decision) -> Decision | None:
        """Home for a fresh battery, at the times the simulator swaps (`FlightBattery`):
        a located LAND at home goes on board instead of the next waypoint; the head at home
        hands over when the plan has the UAV over home and again at take-off; on the ground,
        once disarmed, MAV_CMD_BATTERY_RESET; the take-off starts early enough to hold over
        home at altitude by the take-off round. Then the leg the battery stopped is flown
        (a planner that plans its own returns decides again). None: the mission ends first."""
        timing, clock, state = self.record.timing, self.clock, self.state
        planned = self.battery.fly_home(state.cell, state.rounds)
        takeoff_s = planned.takeoff_s(timing.round_s)
        swap: dict = {"from_cell": state.cell, "landed_s": planned.landed_s, "takeoff_s": takeoff_s}
        self.record.swaps.append(swap)
        # It leaves when its hold ends (ArduPilot) or the item is on board (PX4).
        leaves_ms = decision.hold_end_ms if self.rolling.appends else self.clock.boot_ms_now()
        written = self.rolling.advance(self.items.land(HOME_CELL), decision.hold_end_ms,
                                       self._rest_of_hold(decision))
        self._after_write(written, decision.hold_end_ms, first=self._open_hold)
        self._open_hold = False
        if planned.landed_s > self.scenario.horizon_s:
            return None
        self._hand_over_at_home(planned.landed_s)
        self._wait_vehicle(lambda: not self.vehicle.telemetry.armed, LANDING_TIMEOUT_S,
                           "the vehicle to land and disarm for a fresh battery")
        swap["touchdown_s"] = clock.now_s()
        over_home_ms = self.path.arrival_ms(tuple(self.scenario.grid.centres[HOME_CELL]),
                                            max(self.options.accept_radius_m, 1.0) * 1.5, leaves_ms)
        if over_home_ms is not None:
            self.battery.landed_after(swap["touchdown_s"] - clock.to_flight_s(over_home_ms))
        swap["battery_pct"] = self.vehicle.telemetry.battery_pct
        self._fresh_battery()
        if takeoff_s is None:
            return None
        # Airborne by then, not hovering long on the pack: as long as the slowest take-off yet.
        lead_s = max(self._swap_takeoff_s, self._climb_s + timing.margin_s)
        self._wait_vehicle(lambda: clock.now_s() >= takeoff_s - lead_s, takeoff_s + TAKEOFF_TIMEOUT_S,
                           "the end of the turnaround")
        started_s = clock.now_s()
        self._start_from_here(HOME_CELL)
        self._wait_vehicle(lambda: self._holding_at(HOME_CELL, START_INDEX), TAKEOFF_TIMEOUT_S,
                           "the vehicle to take off again and hold over home")
        swap["airborne_s"] = clock.now_s()
        self._swap_takeoff_s = max(self._swap_takeoff_s, clock.now_s() - started_s + timing.margin_s)
        self.state = LoopState(cell=HOME_CELL, rounds=planned.takeoff_round, departed_ms=clock.boot_ms_now())
        self._wait_vehicle(lambda: clock.now_s() >= takeoff_s, TAKEOFF_TIMEOUT_S, "the take-off round")
        self.battery.start_flight(self._battery_report(), clock.to_boot_ms(takeoff_s))
        self._hand_over_at_home(takeoff_s)
        target = self._decide(HOME_CELL, takeoff_s) if self.steers else decision.target
        swap["visits_before"], swap["resumes_to"] = len(self.record.visits), target
        return self._decision(target)

    def _check_reach_on_report(self, cell: int, target: int) -> None:
        """A fresh pack at home that, by the vehicle's own report, cannot fly the leg: the
        profile promises more than the pack gives; another swap would not help."""
        battery = self.battery
        if target == LAND or cell != HOME_CELL or battery.left_wh < battery.energy.full_wh:
            return
        pct = self.vehicle.telemetry.battery_pct
        raise OperationFailed(
            f"on a fresh battery the vehicle reports {pct} % left, too little to visit cell "
            f"{target} and get back with the {100 * battery.profile.reserve:g} % reserve: its pack gives "
            f"less than --vehicle {battery.profile.name} says ({battery.profile.energy_wh:g} Wh)")

    def _check_failsafe(self) -> None:
        """Before the first take-off on a battery: the vehicle's low-battery failsafe must
        not act above the reserve the plan brings home, or it, not the plan, decides the
        returns (read as a ground station does, PARAM_REQUEST_READ)."""
        flavour = self.vehicle.flavour.name
        if self.battery is None or flavour not in FAILSAFE_PARAMS:
            return
        values = read_params(self.vehicle.link, FAILSAFE_PARAMS[flavour], bytewise=flavour == "PX4")
        why = failsafe_conflict(flavour, values, self.battery.profile.reserve)
        if why is not None:
            raise OperationFailed(f"the vehicle's low-battery failsafe would return it before the plan does: "
                                  f"{why} of --vehicle {self.battery.profile.name} (lower it, or raise the "
                                  "profile's reserve)")

    def _fresh_battery(self) -> None:
        """A full pack on board, the vehicle told so (MAV_CMD_BATTERY_RESET); its reports
        from before are the old pack's."""
        self.vehicle.reset_battery()
        self._battery_reset_at_s = self.vehicle.link.clock.now_s()

    def _hand_over_at_home(self, at_s: float) -> None:
        """The home head's handover at a landing or a take-off (as offline: nobody decided
        it, so only a planner that plans its own returns learns from it)."""
        visit = self._collect(HOME_CELL, at_s)
        if self.steers:
            self.planner.learn(visit)
        self._count(visit)

    def _battery_report(self) -> BatteryReport | None:
        """The vehicle's last battery report (None: none since the last reset)."""
        s = self.vehicle.telemetry.snapshot()
        if s.battery_pct is None or s.battery_at_s is None or s.battery_at_s <= self._battery_reset_at_s:
            return None
        return BatteryReport(s.battery_pct, s.battery_used_wh, s.vehicle_time_s - s.battery_at_s)

    def _battery_view(self) -> tuple[float | None, float | None]:
        """(what the vehicle drew beyond its profile on its path this flight, its absolute
        charge now), by its last battery report; None where it has not said."""
        report = self._battery_report()
        if report is None:
            return None, None
        if self.record.lowest_battery_pct is None or report.pct < self.record.lowest_battery_pct:
            self.record.lowest_battery_pct = report.pct
        battery = self.battery
        report_ms = self.clock.boot_ms_now() - 1000.0 * report.age_s
        t, _, _, ve, vn = self.path.since(battery.flight_start_ms)
        path_wh = path_energy_wh(battery.profile, t, ve, vn, report_ms)
        charge = report.charge_wh(battery.energy.full_wh, battery.profile.hold_w)
        return battery.excess_wh(report, path_wh), charge

    def _battery_record(self) -> None:
        if self.battery is None:
            return
        self.record.endurance = self.battery.stats()
        self.record.returns_on_report = {"excess draw": self.battery.returns_on_excess,
                                         "charge": self.battery.returns_on_charge}

    # ---- visits -----------------------------------------------------------------------

    def _visit_rounds(self, rounds: int, arrival_ms: float | None) -> int:
        """The rounds of this visit: as planned, or if the vehicle got there after its round
        ended, up to the end of the round it really arrived in (as offline a longer leg
        would take more rounds)."""
        timing = self.record.timing
        if arrival_ms is None:
            return rounds
        arrived_s = self.clock.to_flight_s(arrival_ms)
        if arrived_s <= timing.round_end_s(rounds) + LATE_TOLERANCE_S:
            return rounds
        self.record.late_arrivals += 1
        return math.ceil((arrived_s - 1e-6) / timing.round_s)

    def _observe_arrival(self, cell: int, departed_ms: float, planned_s: float) -> float:
        """The vehicle's arrival at `cell`, from its reports (waits until it is there)."""
        target = tuple(self.scenario.grid.centres[cell])
        radius = self._holding_reach_m(1.5)
        found: list[float] = []
        restarted_wall = [time.monotonic()]

        def arrived() -> bool:
            got = self.path.arrival_ms(target, radius, departed_ms)
            if got is not None:
                found.append(got)
                return True
            self._restart_if_stalled(restarted_wall)
            return False

        self._wait_vehicle(arrived, TAKEOFF_TIMEOUT_S + planned_s, f"the vehicle to reach cell {cell}")
        return found[-1]

    def _collect(self, cell: int, visit_s: float) -> Visit:
        """Wait for the head of `cell` to offer from a report at or after `visit_s`; take
        (acknowledge) its events up to then. Closes short at SHORT_VISIT_FRACTION of the margin."""
        timing = self.record.timing
        close_s = visit_s + SHORT_VISIT_FRACTION * timing.margin_s
        while True:
            offer = self._latest_offer(cell)
            if offer is not None and offer.at_s >= visit_s:
                cutoff = visit_s
                break
            if self.clock.now_s() >= close_s:
                self.record.short_visits += 1
                cutoff = offer.at_s if offer is not None else -math.inf
                break
            self._idle_wait(self.clock.wall_for(close_s - self.clock.now_s()))
        if offer is None or cutoff == -math.inf:
            times, irs = np.zeros(0), np.zeros(0)
        else:
            times, irs = self._new_events(offer, cutoff)
            self.source.acknowledge(cell, cutoff)
        with self._offer_cond:
            self._offers.pop(cell, None)
        return Visit(cell, visit_s, times, irs)

    def _new_events(self, offer: Handover, cutoff_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The offered events up to `cutoff_s` that this flight has not counted yet, by id: an
        offer made before the last acknowledgement (late, or repeated) repeats some."""
        n = offer.count_up_to(cutoff_s)
        ids = [(offer.cell, offer.first_index + k) for k in range(n)]
        fresh = [k for k, event_id in enumerate(ids) if event_id not in self._counted]
        self.record.repeated += n - len(fresh)
        for k in fresh:
            self._counted.add(ids[k])
            self.record.event_ids.append(ids[k])
        return offer.event_times_s[fresh], offer.event_irs[fresh]

    def _on_offer(self, offer: Handover) -> None:
        with self._offer_cond:
            self._offers[offer.cell] = offer
            self.record.offers += 1
            self._offer_cond.notify_all()

    def _latest_offer(self, cell: int) -> Handover | None:
        with self._offer_cond:
            return self._offers.get(cell)

    def _count(self, visit: Visit) -> None:
        self.record.visits.append(visit)
        if visit.n_events:
            delays = (visit.arrival_s - visit.event_times_s) / 60.0
            self._voi += float(np.sum(voi(visit.event_irs, delays, self.scenario.params.voi_b_per_min)))
            self._events += visit.n_events
        self.record.flight_s = visit.arrival_s

    # ---- writing ahead ----------------------------------------------------------------

    def _rest_of_hold(self, decision: Decision) -> MissionItem | None:
        """The waypoint being held, with the hold that is left of it until its beat V + h,
        for a vehicle that starts that hold again when the list behind it changes (ArduCopter:
        appended while it holds, it would stay a whole hold longer and miss the next beat).
        Counted to the beat, not to the hold on board, so a vehicle that came late (a late
        write before) is back on the schedule, and lateness does not add up. None otherwise."""
        rolling, state = self.rolling, self.state
        if (self._open_hold or not rolling.appends or not self.vehicle.flavour.restarts_current_on_change
                or rolling.current_index != len(rolling.on_board) - 1
                or not self._holding_at(state.cell, rolling.current_index)):
            return None
        # The vehicle starts the hold again when the write lands, some round trips from now;
        # whole seconds rounded down, so it leaves at most a second early, never late.
        lands_ms = self.clock.boot_ms_now() + self._write_estimate_ms()
        left_s = math.floor(max(0.0, decision.hold_end_ms - lands_ms) / 1000.0)
        return self.items.waypoint(state.cell, float(left_s))

    def _write_estimate_ms(self) -> float:
        """Vehicle milliseconds a two-item partial write takes: about three round trips (the
        link's smoothed round trip; before any was measured, none)."""
        return WRITE_ROUND_TRIPS * 2.0 * self._one_way_ms()

    def _one_way_ms(self) -> float:
        """Vehicle milliseconds a message takes to or from the vehicle: half the link's
        smoothed round trip (none before any was measured)."""
        srtt = self.vehicle.link.resend_timer.state().srtt_s
        return 0.5 * (srtt or 0.0) * self.clock.speedup * 1000.0

    def _send_on_if_late(self, left_s: float, hold_end_ms: float, next_index: int) -> None:
        """The rewritten hold started again when the write landed, `left_s` long. A write
        that landed much later than estimated (lost frames and their resends: at 200x a 20-ms
        resend timer is 4 s of flight) keeps the vehicle there well past the beat, eating the
        slack of the next leg. Then, at the beat, send the vehicle on to the waypoint just
        written (MAV_CMD_DO_SET_MISSION_CURRENT: one round trip, and no mission change, so
        nothing restarts). If that fails, the hold still ends by itself."""
        landed_ms = self.clock.boot_ms_now() - self._one_way_ms()  # the ACK left as it landed
        late_s = (landed_ms - hold_end_ms) / 1000.0 + left_s
        if left_s <= 0.0 or late_s <= SEND_ON_MARGINS * self.record.timing.margin_s:
            return
        held = self.state.cell
        # Link trouble here is met again by the next step, which recovers from it; the write
        # is done and must not be repeated.
        with contextlib.suppress(MissionTransferFailed, CommandRejected, LinkTimeout, VehicleLost):
            self._wait_vehicle(lambda: self.clock.boot_ms_now() >= hold_end_ms - self._one_way_ms(),
                               left_s, f"the end of the hold at cell {held}")
            if self._holding_at(held, next_index - 1):  # else it is on its way already
                self.vehicle.set_current(next_index)
                self.record.send_ons += 1

    def _send_on_at_beat(self, hold_end_ms: float, next_index: int) -> None:
        """A vehicle that flies home when its list ends (ArduPlane) holds a round longer than
        planned (its loiters come early: it flies its own speed and captures the circle where
        it will), so that it is still circling when the next waypoint comes: send it on at
        the beat V + h, as the plan has it leave. If it already left, nothing to do."""
        held = self.state.cell
        with contextlib.suppress(MissionTransferFailed, CommandRejected, LinkTimeout, VehicleLost):
            self._wait_vehicle(lambda: self.clock.boot_ms_now() >= hold_end_ms - self._one_way_ms(),
                               LONG_HOLD_S, f"the end of the hold at cell {held}")
            if self.vehicle.snapshot().mission_current == next_index - 1:  # collected: it was there
                self.vehicle.set_current(next_index)
                self.record.send_ons += 1

    def _after_write(self, written, hold_end_ms: float, first: bool) -> None:
        """Idle time of this write, and a restart if the vehicle ended its list meanwhile."""
        rolling = self.rolling
        onboard_ms = written.onboard_boot_ms
        if first and rolling.appends:
            # The start cell's hold is open-ended: send the vehicle on now.
            rolling.restart_at(written.first_index)
            onboard_ms = self.clock.boot_ms_now()
        elif rolling.appends and self._ended_list(written.first_index):
            rolling.restart_at(written.first_index)
            self.record.restarts += 1
            onboard_ms = self.clock.boot_ms_now()
        self.record.idle_s.append(max(0.0, (onboard_ms - hold_end_ms) / 1000.0))
        self.record.writes = rolling.writes
        self.record.resends = rolling.resends

    def _restart_if_stalled(self, restarted_wall: list[float]) -> None:
        """On a lossy link the report that the vehicle ended its list before the next
        waypoint came may arrive after the write looked for it: look again while waiting."""
        rolling = self.rolling
        if rolling is None or not rolling.appends:
            return
        if time.monotonic() - restarted_wall[0] < self._stall_check_wall_s():
            return
        restarted_wall[0] = time.monotonic()
        if self._ended_list(rolling.first_index):
            rolling.restart_at(rolling.first_index)
            self.record.restarts += 1

    def _stall_check_wall_s(self) -> float:
        """How long to leave a restart to show before looking again: a few of the link's
        round trips (a fast vehicle clock would otherwise fly on idle for most of a fixed
        half second: 100 s at 200x), never longer than STALL_CHECK_WALL_S."""
        rto = self.vehicle.link.resend_timer.rto()
        if rto is None:
            return STALL_CHECK_WALL_S
        return min(STALL_CHECK_WALL_S, STALL_CHECK_ROUND_TRIPS * rto)

    def _ended_list(self, new_index: int) -> bool:
        """Did the vehicle finish its list before `new_index` was on board?"""
        state = self.vehicle.snapshot()
        if state.mission_current is not None and state.mission_current >= new_index:
            return False
        return state.mission_state == MISSION_STATE_COMPLETE

    # ---- the end ----------------------------------------------------------------------

    def _finish_at_horizon(self) -> None:
        horizon = self.scenario.horizon_s
        self._wait_vehicle(lambda: self.clock.now_s() >= horizon, horizon + TAKEOFF_TIMEOUT_S,
                           "the horizon")
        self.record.flight_s = horizon
        self.collect_path()
        self._read_back()
        # On the ground already (landed for a swap whose take-off falls after the horizon):
        # nothing to bring home, and an ArduPlane would never be seen circling there.
        if self.options.return_home and self.vehicle.telemetry.armed:
            self.vehicle.return_to_launch()
            if self.vehicle.flavour.holds_by_circling:  # ArduPlane's RTL ends circling over home
                self._wait_vehicle(self._circling_home, LANDING_TIMEOUT_S, "the vehicle to circle over home")
                return
            self._wait_vehicle(lambda: not self.vehicle.telemetry.armed, LANDING_TIMEOUT_S,
                               "the vehicle to land and disarm")

    def _circling_home(self) -> bool:
        state = self.vehicle.snapshot()
        if state.home is None or state.position is None:
            return False
        east, north = LocalFrame(state.home.lat_deg, state.home.lon_deg).to_en(
            state.position.lat_deg, state.position.lon_deg)
        return math.hypot(float(east), float(north)) <= 1.5 * self._circle_radius_m()

    def _read_back(self) -> None:
        """Download the mission and compare it with what the loop wrote (`readback`)."""
        on_board = self.rolling.on_board
        try:
            self.vehicle.missions.verify(on_board)
        except MissionTransferFailed as failure:
            self.record.readback = {"items": len(on_board), "identical": False, "detail": str(failure)}
        else:
            self.record.readback = {"items": len(on_board), "identical": True}

    def collect_path(self) -> None:
        """The reported path so far into the record (flight seconds, network ENU)."""
        if self.clock.epoch_boot_ms is None:
            return
        end = min(self.scenario.horizon_s, max(self.record.flight_s, self.clock.now_s()))
        t, x, y = self.path.flight_path(self.clock, end)
        self.record.path_t_s, self.record.path_x_m, self.record.path_y_m = t, x, y

    # ---- helpers ----------------------------------------------------------------------

    def _decision_budget_wall_s(self) -> float:
        """Wall time a decision needs on this link, as measured so far (`link_budget`)."""
        link = self.vehicle.link
        timer = link.resend_timer
        return decision_budget_wall_s(LATENCY_BUDGET_WALL_S, link.downlink.loss(), timer.state().srtt_s,
                                      timer.rto() or timer.floor_s)

    def _leave_return_modes(self) -> None:
        """After a previous flight the vehicle sits in RTL or LAND, where PX4 refuses to arm:
        hold first, as a ground station operator would."""
        telemetry = self.vehicle.telemetry
        if telemetry.armed or telemetry.mode not in (FlightMode.RTL, FlightMode.LAND):
            return
        with contextlib.suppress(ModeUnavailable, CommandRejected):  # then arming says why
            self.vehicle.set_mode(FlightMode.HOLD)

    def _home_latlon(self) -> tuple[float, float]:
        """Where the vehicle takes off: its home (or position), which must be in the network.
        Waits until it reports a position it navigates by (a vehicle just booted reports 0, 0
        until its EKF uses GPS; `preflight`), and, with no speedup given, until its clock's
        speed is measured: the schedule depends on it."""
        self._wait_vehicle(lambda: self.vehicle.telemetry.position is not None, POSITION_TIMEOUT_S,
                           "the vehicle's first position report")
        spot = self.preflight.wait_position()
        give_up = time.monotonic() + RATE_WAIT_WALL_S
        while self.options.speedup_hint is None and self.vehicle.link.clock.rate() is None:
            if time.monotonic() > give_up:
                break  # a vehicle that reports no time: take it as real time
            self._idle_wait(WAKE_WALL_S)
        state = self.vehicle.snapshot()
        spot = state.home or spot
        if not bool(self.area.contains_latlon(spot.lat_deg, spot.lon_deg)):
            frame = self.area.frame
            raise OperationFailed(
                f"the vehicle is at {spot.lat_deg:.6f}, {spot.lon_deg:.6f}, outside the "
                f"{self.area.grid.width_m / 1000:g} x {self.area.grid.height_m / 1000:g} km network "
                f"centred at {frame.lat0:.6f}, {frame.lon0:.6f} (--origin)")
        return spot.lat_deg, spot.lon_deg

    def _checked(self, target: object) -> int:
        n = self.scenario.grid.n_cells
        if type(target) is int and 0 <= target < n:
            return target
        try:
            cell = int(target)  # type: ignore[call-overload]
        except (TypeError, ValueError):
            cell = -1
        if cell != target or not 0 <= cell < n:
            raise OperationFailed(f"planner {self.planner.name!r} returned {target!r}, "
                                  f"not a cell of 0..{n - 1}")
        return cell

    def _circle_radius_m(self) -> float:
        """How far from a cell's centre the vehicle holds: 0 hovering, a fixed wing's circle."""
        return self.circle.radius_m

    def _holding_reach_m(self, accept_radii: float) -> float:
        """How far from a cell's centre the vehicle counts as there: `accept_radii` of the
        acceptance radius, and a circling vehicle's circle with the slack it flies outside it."""
        circle = self._circle_radius_m() * (1 + CIRCLE_SLACK)
        return max(self.options.accept_radius_m, 1.0) * accept_radii + circle

    def _flight_amsl_m(self) -> float:
        """The flight altitude above sea level (home's height, else the position's ground)."""
        state = self.vehicle.snapshot()
        if state.home is not None:
            return state.home.alt_amsl_m + self.options.alt_m
        if state.position is None:
            return self.options.alt_m
        return state.position.alt_amsl_m - state.position.rel_alt_m + self.options.alt_m

    def _holding_at(self, cell: int, index: int) -> bool:
        state = self.vehicle.snapshot()
        if state.mission_current != index or state.position is None:
            return False
        east, north = self.area.frame.to_en(state.position.lat_deg, state.position.lon_deg)
        cx, cy = self.scenario.grid.centres[cell]
        near = math.hypot(float(east) - cx, float(north) - cy) <= self._holding_reach_m(2.0)
        alt_tolerance = max(1.0, 0.05 * self.options.alt_m)
        return near and abs(state.position.rel_alt_m - self.options.alt_m) <= alt_tolerance

    def _wait_vehicle(self, done: Callable[[], bool], timeout_vehicle_s: float, what: str) -> None:
        """Until `done()`, checking the stop request and the heartbeat; vehicle-time timeout."""
        from uavmon.mavlink.deadline import Deadline

        deadline = Deadline(timeout_vehicle_s, self.vehicle.link.clock)
        while not done():
            if deadline.expired():
                raise LinkTimeout(f"timed out after {deadline.describe()} waiting for {what} "
                                  f"({self._vehicle_summary()})")
            self._idle_wait(WAKE_WALL_S)

    def _vehicle_summary(self) -> str:
        """What the vehicle last reported, for an error that says why a wait gave up."""
        s = self.vehicle.snapshot()
        parts = [f"mode {s.mode_name or 'unknown'}", "armed" if s.armed else "disarmed"]
        if s.mission_current is not None:
            parts.append(f"mission item {s.mission_current}"
                         + ("" if s.mission_total is None else f" of {s.mission_total}"))
        if s.position is not None:
            east, north = self.area.frame.to_en(s.position.lat_deg, s.position.lon_deg)
            parts.append(f"at {float(east):.0f} m E, {float(north):.0f} m N, {s.position.rel_alt_m:.0f} m up")
        return "the vehicle reports " + ", ".join(parts)

    def _idle_wait(self, wall_s: float) -> None:
        """Sleep until an offer comes or `wall_s` passes (at most WAKE_WALL_S); checks that the
        flight may go on."""
        if self.should_stop():
            raise FlightStopped()
        if not self.vehicle.connected:
            raise VehicleLost("vehicle heartbeat lost during the flight")
        if self.recovery.interrupted:
            raise VehicleLost("the vehicle rebooted during the flight")
        with self._offer_cond:
            self._offer_cond.wait(timeout=min(max(wall_s, 0.0005), WAKE_WALL_S))
        self._progress(force=False)

    def _progress(self, force: bool) -> None:
        if self.on_progress is None:
            return
        now = time.monotonic()
        if not force and now - self._last_progress_wall < 0.2:
            return
        self._last_progress_wall = now
        flight_s = self.clock.now_s() if self.clock.epoch_boot_ms is not None else 0.0
        battery = self.battery
        flights, ground_s = (1, 0.0) if battery is None else (battery.flights, battery.ground_s)
        self.on_progress(FlightProgress(max(0.0, min(flight_s, self.scenario.horizon_s)),
                                        self.scenario.horizon_s, len(self.record.visits), self._events,
                                        self._voi, float(sum(self.record.idle_s)), self.record.decisions,
                                        flights, ground_s))
