"""Flies the mission on board: one navigation item at a time, DO items on the way.

Navigation items: WAYPOINT (fly there, come within the acceptance radius, hold param1 s),
LOITER_UNLIM, LOITER_TIME, LOITER_TURNS, TAKEOFF, LAND, RETURN_TO_LAUNCH (and SPLINE/VTOL
variants flown as their plain twins). DO items run instantly as they are passed:
DO_CHANGE_SPEED (param2 m/s) and DO_JUMP (param1 target, param2 repeats, -1 for ever); any
other accepted DO item is skipped, as the firmware skips what it cannot do.

What happens when the list changes under a flying mission is the vehicle's choice (it calls
`start` again for PX4; ArduCopter calls `restart_current` after any write), so this
class only ever reads `items` when it moves to the next item.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sitl_mock.flight import Flight
from sitl_mock.kinematics import Vec3
from uavmon.mission.items import MissionItem

if TYPE_CHECKING:
    from sitl_mock.firmware import Firmware

MISSION_STATE_NO_MISSION, MISSION_STATE_NOT_STARTED, MISSION_STATE_ACTIVE = 1, 2, 3
MISSION_STATE_PAUSED, MISSION_STATE_COMPLETE = 4, 5

CMD_WAYPOINT, CMD_LOITER_UNLIM, CMD_LOITER_TURNS, CMD_LOITER_TIME = 16, 17, 18, 19
CMD_RTL, CMD_LAND, CMD_TAKEOFF, CMD_SPLINE_WAYPOINT = 20, 21, 22, 82
CMD_VTOL_TAKEOFF, CMD_VTOL_LAND = 84, 85
CMD_DO_JUMP, CMD_DO_CHANGE_SPEED, CMD_DO_LAND_START = 177, 178, 189
LAND_COMMANDS = (CMD_LAND, CMD_VTOL_LAND)
NAV_LIKE = {CMD_SPLINE_WAYPOINT: CMD_WAYPOINT, CMD_VTOL_TAKEOFF: CMD_TAKEOFF, CMD_VTOL_LAND: CMD_LAND}
NAV = {CMD_WAYPOINT, CMD_LOITER_UNLIM, CMD_LOITER_TURNS, CMD_LOITER_TIME, CMD_RTL, CMD_LAND,
       CMD_TAKEOFF, 92, 93, 94} | set(NAV_LIKE)


@dataclass
class RunnerEvents:
    """How the runner tells the vehicle what happened."""

    reached: Callable[[int, float], None]  # (seq, simulated time it was reached)
    current_changed: Callable[[int], None]
    completed: Callable[[float], None]
    touched_down: Callable[[float], None]
    rtl_params: Callable[[], tuple[float, float]]  # (return altitude, loiter seconds at home)
    started: Callable[[int, MissionItem], None] | None = None  # an item begins (nav or DO)


class MissionRunner:
    """Executes `items` on a `Flight`, from `current` on."""

    def __init__(self, flight: Flight, flavour: Firmware, to_enu: Callable[[MissionItem], Vec3],
                 events: RunnerEvents) -> None:
        self.flight = flight
        self.flavour = flavour
        self.to_enu = to_enu
        self.events = events
        self.items: list[MissionItem] = []
        self.first_seq = 1 if flavour.home_at_seq0 else 0
        self.current = self.first_seq
        self.state = MISSION_STATE_NO_MISSION
        self.running = False
        self.executing: int | None = None  # the nav item being flown, as the firmware keeps a copy
        self.nav_loaded = False  # ArduPilot: a nav command is loaded (MISSION_CURRENT reports it)
        self.flying_command: int | None = None  # the command `executing` is flown as
        # AP_Mission's in_landing_sequence: set when a LAND (or DO_LAND_START) starts, cleared
        # by a takeoff, a jump to an item, a reset or the mission's end; an upload keeps it.
        self.in_landing_sequence = False
        self._jumps_left: dict[int, int] = {}
        self._token = 0  # invalidates callbacks of an item that was abandoned

    # ------------------------------------------------------------------ list
    def set_items(self, items: list[MissionItem]) -> None:
        self.items = items
        if len(items) <= self.first_seq:
            self.state = MISSION_STATE_NO_MISSION
        elif self.state == MISSION_STATE_NO_MISSION:
            self.state = MISSION_STATE_NOT_STARTED
            self.current = self.first_seq

    @property
    def has_mission(self) -> bool:
        return len(self.items) > self.first_seq

    def starts_with_takeoff(self) -> bool:
        return self.takeoff_next(self.first_seq)

    def takeoff_next(self, seq: int) -> bool:
        """Is the first navigation command at or after `seq` a takeoff?"""
        for item in self.items[seq:]:
            if item.command in NAV:
                return NAV_LIKE.get(item.command, item.command) == CMD_TAKEOFF
        return False

    def resumes_with_takeoff(self) -> bool:
        """AP_Mission::starts_with_takeoff_cmd: from the nav command it would resume at (the
        loaded one, else the first)."""
        return self.takeoff_next(self.current if self.nav_loaded else self.first_seq)

    # ------------------------------------------------------------------ control
    def start(self, t: float, seq: int | None = None) -> None:
        """Fly from `seq` (default: where it stopped, or the start after completion)."""
        if seq is None:
            seq = self.first_seq if self.state == MISSION_STATE_COMPLETE else self.current
        if seq == 0 and self.first_seq == 1:
            seq = 1
        self._jumps_left = {} if self.state != MISSION_STATE_PAUSED else self._jumps_left
        self.running = True
        self._execute(t, seq)

    def begin(self, t: float) -> None:
        """ArduCopter entering AUTO while it cannot fly yet (disarmed, or waiting for
        MISSION_START): the mission runs, holding its first nav command, and nothing moves."""
        if self.running:
            return
        if not self.has_mission:
            self.state = MISSION_STATE_COMPLETE  # started with nothing: done at once
            return
        seq = self.first_seq if self.state == MISSION_STATE_COMPLETE else max(self.current, self.first_seq)
        while seq < len(self.items) and self.items[seq].command not in NAV:
            seq += 1
        if seq >= len(self.items):
            return
        self.current = seq
        self.nav_loaded = True
        self.state = MISSION_STATE_ACTIVE
        self._announce(seq, self.items[seq])
        self.events.current_changed(seq)

    def reset(self) -> None:
        """ArduCopter on disarm: back to the start, no command loaded (AP_Mission::reset)."""
        self.nav_loaded = False
        self.current = self.first_seq
        self._jumps_left = {}
        self.in_landing_sequence = False

    def in_wp_submode(self) -> bool:
        """ArduCopter's AUTO flies this command with its waypoint controller (SubMode::WP):
        a waypoint, a timed or unlimited loiter, or a located LAND while it flies there; not
        a takeoff, RTL, descent or circle."""
        if not self.running or self.executing is None or self.flight.activity == "takeoff":
            return False
        command = self.flying_command
        if command in (CMD_WAYPOINT, CMD_LOITER_UNLIM, CMD_LOITER_TIME):
            return True
        return command == CMD_LAND and self.flight.activity == "goto"

    def restart_current(self, t: float) -> bool:
        """Fly the nav command at the current index again from where the vehicle is, with its
        hold in full (AP_Mission::restart_current_nav_cmd); False if nothing can restart."""
        seq = self.executing
        if not self.running or seq is None or seq < self.first_seq or seq >= len(self.items):
            return False
        self._execute(t, seq)
        return True

    def _announce(self, seq: int, item: MissionItem) -> None:
        if self.events.started is not None:
            self.events.started(seq, item)

    def pause(self, t: float) -> None:
        """Leave mission mode: the airframe is someone else's now."""
        if self.running or self.state == MISSION_STATE_ACTIVE:
            self.running = False
            self._token += 1
            self.executing = None
            if self.state == MISSION_STATE_ACTIVE:
                self.state = MISSION_STATE_PAUSED

    def set_current(self, t: float, seq: int) -> None:
        """Jump to `seq`: fly it now if running, else start there next time."""
        self.current = seq
        self.nav_loaded = True
        self.in_landing_sequence = False
        self.events.current_changed(seq)
        if self.state == MISSION_STATE_COMPLETE:
            self.state = MISSION_STATE_PAUSED
        if self.running:
            self._execute(t, seq)

    # ------------------------------------------------------------------ execution
    def _execute(self, t: float, seq: int) -> None:
        self._token += 1
        for _ in range(len(self.items) + 64):  # DO items and jumps, bounded
            if seq >= len(self.items):
                self._complete(t)
                return
            item = self.items[seq]
            if item.command in NAV:
                self._fly(t, seq, item)
                return
            seq = self._do(item, seq, t)
        self._complete(t)  # a DO_JUMP loop with no navigation item in it

    def _do(self, item: MissionItem, seq: int, t: float) -> int:
        """Run a DO item; the index of the next item to look at. ArduCopter reports every DO
        item but a jump as reached once run (`ModeAuto::verify_command`)."""
        if item.command == CMD_DO_LAND_START:
            self.in_landing_sequence = True
        if item.command != CMD_DO_JUMP:
            self._announce(seq, item)
            if self.flavour.reached_for_do_items:
                self.events.reached(seq, t)
        if item.command == CMD_DO_CHANGE_SPEED and item.param2 > 0:
            self.flight.perf.cruise = float(item.param2)
        if item.command == CMD_DO_JUMP:
            target = int(item.param1)
            repeats = int(item.param2)
            left = self._jumps_left.setdefault(seq, repeats)
            if 0 <= target < len(self.items) and (left != 0):
                if left > 0:
                    self._jumps_left[seq] = left - 1
                return target
        return seq + 1

    def _fly(self, t: float, seq: int, item: MissionItem) -> None:
        self.current = seq
        self.executing = seq
        self.nav_loaded = True
        self.state = MISSION_STATE_ACTIVE
        self._announce(seq, item)
        self.events.current_changed(seq)
        token = self._token
        command = NAV_LIKE.get(item.command, item.command)
        self.flying_command = command
        if command == CMD_LAND:
            self.in_landing_sequence = True
        elif command == CMD_TAKEOFF:
            self.in_landing_sequence = False
        target = self._target(t, item)

        def done(t_done: float) -> None:
            if token != self._token:
                return
            if command != CMD_LAND or self.flavour.reached_for_final_land:
                self.events.reached(seq, t_done)
            self._execute(t_done, seq + 1)

        flight = self.flight
        low = flight.landed or flight.position(t)[2] < 0.5
        if command == CMD_TAKEOFF:
            flight.takeoff(t, max(target[2], self.flavour.takeoff_alt_m), done)
        elif low and command not in (CMD_LAND, CMD_RTL):
            # PX4 climbs before flying a mission that starts on the ground without a takeoff.
            climb_to = max(target[2], self.flavour.takeoff_alt_m)
            flight.takeoff(t, climb_to, lambda t2: self._fly(t2, seq, item) if token == self._token else None)
        elif command == CMD_WAYPOINT:
            flight.goto(t, target, self._radius(item), self._hold_s(item), done)
        elif command == CMD_LOITER_TIME:  # ArduPlane: always WP_LOITER_RAD, param3's sign the way round
            flight.loiter(t, target, self._radius(item), max(item.param1, 0.0), done,
                          clockwise=item.param3 >= 0)
        elif command == CMD_LOITER_TURNS:
            flight.loiter_turns(t, target, self._radius(item), max(item.param1, 0.0), abs(item.param3),
                                item.param3 >= 0, done)
        elif command in (CMD_LOITER_UNLIM, 92, 93, 94):
            flight.hold_forever(t, target, self._radius(item), abs(item.param3), item.param3 >= 0)
        elif command == CMD_LAND:
            at = (target[0], target[1]) if (item.x or item.y) else None
            flight.land(t, lambda t2: self._landed(t2, seq, command, token), at)
        elif command == CMD_RTL:
            rtl_alt, loiter_s = self.events.rtl_params()
            flight.rtl(t, rtl_alt, loiter_s, lambda t2: self._landed(t2, seq, command, token))

    def _landed(self, t: float, seq: int, command: int, token: int) -> None:
        if token != self._token:
            return
        # ArduCopter's land detector disarms before verify_land sees the landing: no REACHED
        # for a LAND (an RTL is verified first, then the mission ends and disarms).
        disarmed_first = command == CMD_LAND and self.flavour.land_disarms_first
        if self.flavour.reached_for_final_land and not disarmed_first:
            self.events.reached(seq, t)
        self.events.touched_down(t)
        if token != self._token:
            return  # the vehicle took the mission elsewhere on touchdown (ArduCopter: disarmed)
        if command == CMD_LAND and not self.flavour.land_completes_mission:
            return  # ArduPlane: still on its LAND, in its landing sequence, until told otherwise
        self._complete(t)

    def _complete(self, t: float) -> None:
        self.in_landing_sequence = False
        self.running = False
        self.executing = None
        self.state = MISSION_STATE_COMPLETE
        self._token += 1
        self.events.completed(t)

    # ------------------------------------------------------------------ item geometry
    def _target(self, t: float, item: MissionItem) -> Vec3:
        here = self.flight.position(t)
        if item.x == 0 and item.y == 0:
            e, n = here[0], here[1]
        else:
            e, n, _ = self.to_enu(item)
        up = self.to_enu(item)[2]
        if up == 0.0 and item.command == CMD_WAYPOINT and self.flavour.zero_alt_keeps_altitude:
            up = here[2]  # ArduPilot: altitude 0 means "keep the current altitude"
        return (e, n, up)

    def _radius(self, item: MissionItem) -> float:
        if self.flavour.item_acceptance_radius_used and item.param2 > 0:
            return float(item.param2)
        return self.flavour.acceptance_radius_m

    def _hold_s(self, item: MissionItem) -> float:
        return max(float(item.param1), 0.0)
