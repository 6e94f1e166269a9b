"""When the link or the vehicle goes away mid-flight: pause, wait for it, look, and say how to go on.

The loop hands every failure of a step to `LinkRecovery.recover`. What can be recovered:

* the vehicle's heartbeat was lost (a radio out of range, a vehicle that rebooted or was
  restarted, with its mission store or not): the flight pauses, the heads make no offers,
  and the loop waits up to `reconnect_timeout_s` (wall) for heartbeats on the same link;
* a step that timed out on a vehicle that is still there (a very lossy link): tried again,
  a few times.

A refusal (a NACK, a rejected command) is not link trouble and ends the flight as before.
Once the vehicle is back, its mission is read again and compared with what the loop put on
board: the flight goes on where it was if the vehicle did not reboot, still flies that
mission in mission mode and is armed; otherwise (it rebooted and sits on the ground, or its
GCS-loss failsafe sent it home or made it land) the loop puts it back on track (`reseat`).
Each recovery is recorded: when, for how long, whether it rebooted, what was on board (and
whether a write the trouble cut short had landed: the vehicle stores before it acknowledges).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from uavmon.mavlink.errors import CommandRejected, LinkTimeout, MissionTransferFailed, VehicleLost
from uavmon.mavlink.flavour import FlightMode
from uavmon.mavlink.mission_transfers import list_difference

REGAIN_ANNOUNCE_WAIT_S = 3.0  # wall: for the link to say whether the vehicle rebooted
RETRIES_IN_PLACE = 3  # a step that timed out with the vehicle still there is tried this often
POLL_S = 0.02
_TROUBLE = (VehicleLost, LinkTimeout, MissionTransferFailed)


@dataclass
class Recovery:
    """One recovery, as the flight's JSON reports it."""

    flight_s: float | None  # where the flight was when the trouble came
    lost_s: float  # wall seconds until the vehicle was back (0: it never went)
    rebooted: bool
    mission_on_board: bool | None  # the vehicle still held the loop's mission (None: unread)
    resumed_in_place: bool
    cause: str
    # a write the trouble cut short was found on board (None: no write was under way)
    last_write_landed: bool | None = None

    def as_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


class LinkRecovery:
    """Pauses and resumes one flight on one vehicle (see the module docstring)."""

    def __init__(self, vehicle, reconnect_timeout_s: float, should_stop: Callable[[], bool],
                 stopped: type[Exception]) -> None:
        self.vehicle = vehicle
        self.reconnect_timeout_s = reconnect_timeout_s
        self.should_stop = should_stop
        self.stopped = stopped
        self.records: list[Recovery] = []
        self._in_place = 0
        self._regained = threading.Event()
        self._rebooted = False
        self.interrupted = False  # the link said the vehicle was lost (or rebooted) since last handled
        vehicle.link.on_lost(self._on_lost)
        vehicle.link.on_regained(self._on_regained)

    def close(self) -> None:
        self.vehicle.link.remove_callbacks(self._on_lost, self._on_regained)

    def _on_lost(self) -> None:
        # `_rebooted` is kept: a reboot seen earlier in the same trouble (a second, short loss
        # may follow it) is still a reboot; `wait_back` clears it when it reports it.
        self._regained.clear()
        self.interrupted = True

    def _on_regained(self, rebooted: bool) -> None:
        self._rebooted = self._rebooted or rebooted
        self._regained.set()

    @staticmethod
    def is_trouble(exc: BaseException) -> bool:
        """Link trouble the flight may survive (not a refusal by the vehicle)."""
        if isinstance(exc, MissionTransferFailed) and exc.result is not None:
            return False  # the vehicle answered with a NACK: it refused
        return isinstance(exc, _TROUBLE) and not isinstance(exc, CommandRejected)

    def wait_back(self, cause: BaseException, flight_s: float | None) -> Recovery:
        """Block until the vehicle is there again (raises `VehicleLost` after the timeout,
        re-raises `cause` after too many timeouts with the vehicle present)."""
        link = self.vehicle.link
        started = time.monotonic()
        lost = not link.vehicle_connected or isinstance(cause, VehicleLost) or self.interrupted
        if not lost:
            self._in_place += 1
            if self._in_place > RETRIES_IN_PLACE:
                raise cause
            return Recovery(flight_s, 0.0, False, None, True, str(cause))
        deadline = started + self.reconnect_timeout_s
        connected_since: float | None = None
        while True:
            if self.should_stop():
                raise self.stopped()
            now = time.monotonic()
            if link.vehicle_connected:
                if self._regained.is_set():
                    break
                connected_since = connected_since or now
                if now - connected_since > REGAIN_ANNOUNCE_WAIT_S:
                    break  # heartbeats again, no word on a reboot: look at the vehicle itself
            else:
                connected_since = None
            if now > deadline:
                raise VehicleLost(f"the vehicle's heartbeat was lost during the flight and did not come "
                                  f"back within {self.reconnect_timeout_s:g} s") from cause
            time.sleep(POLL_S)
        self._in_place = 0
        self.interrupted = False
        rebooted, self._rebooted = self._rebooted, False
        lost_s = max(time.monotonic() - started, 1e-3)  # > 0: it did go (a reboot may be that quick)
        return Recovery(flight_s, lost_s, rebooted, None, False, str(cause))

    def on_track(self, recovery: Recovery, expected: Sequence, in_flight: Sequence | None = None) -> bool:
        """Does the vehicle still fly the loop's mission, as it was? (Reads the mission.)

        `in_flight` is the list a write the trouble cut short leaves if it landed: a vehicle
        stores a list before it acknowledges it, so a cut between the two loses only the ACK.
        Holding that list is holding the loop's mission too."""
        vehicle = self.vehicle
        try:
            on_board = vehicle.download_mission().items

            def holds(items: Sequence) -> bool:
                return list_difference(list(items), on_board, vehicle.flavour) is None

            if in_flight is not None:
                recovery.last_write_landed = holds(in_flight)
            recovery.mission_on_board = bool(recovery.last_write_landed or holds(expected))
        except MissionTransferFailed:
            recovery.mission_on_board = None
        state = vehicle.snapshot()
        recovery.resumed_in_place = bool(
            not recovery.rebooted and recovery.mission_on_board and state.armed
            and state.mode is FlightMode.MISSION)
        self.records.append(recovery)
        return recovery.resumed_in_place
