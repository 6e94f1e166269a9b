"""The short mission the loop keeps ahead of the vehicle: one more waypoint per decision.

The vehicle is never given more than the next cell, since the planner has not chosen the
one after. A visit is one item, or two for a fixed wing flying into its circle (a waypoint
where its track meets the circle, then the loiter: `uavmon.fly.loiter_entry`).

How a waypoint is added without disturbing the item being flown depends on what the
vehicle does with a changed mission (`Vehicle.keeps_current_item_on_upload`):

- A vehicle that flies its current item to its end first (ArduPilot) gets the waypoint
  appended (MISSION_WRITE_PARTIAL_LIST, a few milliseconds), and flies on to it when its
  hold ends. The list grows by one item per decision; when it would pass the vehicle's item
  limit, it is replaced by a short one that starts with the remainder of the current hold.
- A vehicle that starts again at the upload's `current` item (PX4, generic) gets a short
  list, [the item it holds, cruise speed, the new waypoint], with `current` on the speed
  item: it leaves for the new waypoint the moment the upload is complete, so its waypoints
  carry a long hold that only ends it if the loop falls silent.

A write the link cut short may still have landed: the vehicle stores a list before it
acknowledges it, and a power or radio cut between the two loses only the ACK. The list that
write would leave on board is kept (`in_flight`) until the write is confirmed, so a recovery
can tell the vehicle's list apart from a stranger's, and `write_landed` takes it as on board:
a visit that landed is then not written a second time when the loop tries it again.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from uavmon.fly.path import FlightClock
from uavmon.mavlink.mission_transfers import list_difference
from uavmon.mission.items import MissionItem

LONG_HOLD_S = 3600.0  # a waypoint's hold when the next upload, not the hold, ends it


@dataclass(frozen=True)
class _Write:
    """A write not yet confirmed: the whole list it leaves on board, where the loop then
    stands in it, and the visit it puts on board (None: the first list). `whole` is False
    for a write that is more than its list (a compaction also moves the current item)."""

    items: list[MissionItem]
    current_index: int
    first_index: int
    visit: list[MissionItem] | None = None
    whole: bool = True


def _numbered(items: Sequence[MissionItem]) -> list[MissionItem]:
    return [replace(item, seq=i) for i, item in enumerate(items)]


@dataclass(frozen=True)
class Written:
    """A visit now on board: the index of its waypoint (the last item written) and of the
    first item written (where the vehicle goes on to: the same unless an entry comes first),
    and the vehicle time (ms, estimated) when the write completed."""

    index: int
    onboard_boot_ms: float
    entry_index: int | None = None

    @property
    def first_index(self) -> int:
        return self.index if self.entry_index is None else self.entry_index


class RollingMission:
    """The loop's mission on one vehicle (see the module docstring)."""

    def __init__(self, vehicle, clock: FlightClock, speed_item: MissionItem, max_items: int) -> None:
        self.vehicle = vehicle
        self.clock = clock
        self.speed_item = speed_item
        self.max_items = max_items
        self.on_board: list[MissionItem] = []
        self.current_index = 0  # the waypoint the vehicle flies or holds
        self.first_index = 0  # the first item of the last write (an entry, else that waypoint)
        self.writes = 0
        self.compactions = 0
        self._in_flight: _Write | None = None  # the write under way, or one the link cut short
        self._landed_visit: list[MissionItem] | None = None  # a visit found on board, its ACK lost

    @property
    def in_flight(self) -> list[MissionItem] | None:
        """The list on board if the unconfirmed write landed (None: every write confirmed)."""
        return None if self._in_flight is None else list(self._in_flight.items)

    def write_landed(self) -> None:
        """The vehicle holds the unconfirmed write's list (a recovery read it): take it as on
        board, as if its ACK had come."""
        write = self._in_flight
        if write is None or not write.whole:
            return  # a compaction is tried again: its jump to the first item may be missing
        self._in_flight = None
        self._take(write)
        self._landed_visit = write.visit

    def _take(self, write: _Write) -> None:
        self.on_board = list(write.items)
        self.current_index = write.current_index
        self.first_index = write.first_index

    def _write(self, write: _Write, send: Callable[[], object]) -> None:
        """`send` the write, keeping it as in flight until it returns (confirmed)."""
        self._landed_visit = None
        self._in_flight = write
        send()
        self._in_flight = None
        self._take(write)
        self.writes += 1

    @property
    def appends(self) -> bool:
        """True when waypoints are appended behind the current item (ArduPilot)."""
        return self.vehicle.keeps_current_item_on_upload

    def begin(self, items: Sequence[MissionItem], current_index: int) -> None:
        """Upload the first list (takeoff, speed, the start cell), verified by read-back."""
        write = _Write(_numbered(items), current_index, current_index)
        self._write(write, lambda: self.vehicle.upload_mission(list(items), verify=True))

    def advance(self, visit: MissionItem | Sequence[MissionItem], hold_end_boot_ms: float,
                rest_of_hold: MissionItem | None = None) -> Written:
        """Put `visit` (its waypoint, or the items that end with it) on board after the
        current item.

        `hold_end_boot_ms` is when the current item's hold is meant to end: if the list must be
        replaced, its first item holds for what is left of it. `rest_of_hold` (appending only)
        rewrites the current item in the same write, for a vehicle that restarts it.
        """
        items = [visit] if isinstance(visit, MissionItem) else list(visit)
        landed = self._landed_visit
        if landed is not None and list_difference(items, landed) is None:
            self._landed_visit = None  # the same visit again, after a recovery found it on board
            self.writes += 1
        elif self.appends and len(self.on_board) + len(items) <= self.max_items:
            kept = self.on_board if rest_of_hold is None or not self.on_board else [
                *self.on_board[:-1], rest_of_hold]
            after = _numbered([*kept, *items])
            write = _Write(after, len(after) - 1, len(after) - len(items), items)
            self._write(write, lambda: self.vehicle.append_mission(items, replace_last=rest_of_hold))
        elif self.appends:
            self._compact(items, hold_end_boot_ms)
        else:
            window = _numbered([self.on_board[self.current_index], self.speed_item, *items])
            write = _Write(window, len(window) - 1, len(window) - len(items), items)
            self._write(write, lambda: self.vehicle.upload_mission(window, current=1))
        index = self.current_index
        entry = self.first_index if len(items) > 1 else None
        return Written(index, self.clock.boot_ms_now(), entry)

    def _compact(self, items: list[MissionItem], hold_end_boot_ms: float) -> None:
        """A full list on an appending vehicle: upload [rest of the hold, speed, *items] and
        jump to its first item (the vehicle is holding at that spot already)."""
        held = self.on_board[self.current_index]
        left_s = max(0.0, (hold_end_boot_ms - self.clock.boot_ms_now()) / 1000.0)
        window = _numbered([replace(held, param1=float(int(left_s + 0.999))), self.speed_item, *items])
        write = _Write(window, len(window) - 1, len(window) - len(items), items, whole=False)

        def send() -> None:
            self.vehicle.upload_mission(window)
            self.vehicle.set_current(0)

        self._write(write, send)
        self.compactions += 1

    def restart_at(self, index: int) -> None:
        """The vehicle ended its list before the waypoint came: send it on from `index`."""
        self.vehicle.start_mission(from_seq=index)

    @property
    def resends(self) -> int:
        return self.vehicle.protocol.resends
