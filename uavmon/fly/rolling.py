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
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from uavmon.fly.path import FlightClock
from uavmon.mission.items import MissionItem

LONG_HOLD_S = 3600.0  # a waypoint's hold when the next upload, not the hold, ends it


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

    @property
    def appends(self) -> bool:
        """True when waypoints are appended behind the current item (ArduPilot)."""
        return self.vehicle.keeps_current_item_on_upload

    def begin(self, items: Sequence[MissionItem], current_index: int) -> None:
        """Upload the first list (takeoff, speed, the start cell), verified by read-back."""
        self.vehicle.upload_mission(list(items), verify=True)
        self.on_board = list(items)
        self.current_index = current_index
        self.first_index = current_index
        self.writes += 1

    def advance(self, visit: MissionItem | Sequence[MissionItem], hold_end_boot_ms: float,
                rest_of_hold: MissionItem | None = None) -> Written:
        """Put `visit` (its waypoint, or the items that end with it) on board after the
        current item.

        `hold_end_boot_ms` is when the current item's hold is meant to end: if the list must be
        replaced, its first item holds for what is left of it. `rest_of_hold` (appending only)
        rewrites the current item in the same write, for a vehicle that restarts it.
        """
        items = [visit] if isinstance(visit, MissionItem) else list(visit)
        if self.appends and len(self.on_board) + len(items) <= self.max_items:
            self.on_board = self.vehicle.append_mission(items, replace_last=rest_of_hold)
            index = len(self.on_board) - 1
        elif self.appends:
            index = self._compact(items, hold_end_boot_ms)
        else:
            window = [self.on_board[self.current_index], self.speed_item, *items]
            self.vehicle.upload_mission(window, current=1)
            self.on_board = [replace(item, seq=i) for i, item in enumerate(window)]
            index = len(window) - 1
        self.writes += 1
        self.current_index = index
        self.first_index = index - len(items) + 1
        entry = self.first_index if len(items) > 1 else None
        return Written(index, self.clock.boot_ms_now(), entry)

    def _compact(self, items: list[MissionItem], hold_end_boot_ms: float) -> int:
        """A full list on an appending vehicle: upload [rest of the hold, speed, *items] and
        jump to its first item (the vehicle is holding at that spot already)."""
        held = self.on_board[self.current_index]
        left_s = max(0.0, (hold_end_boot_ms - self.clock.boot_ms_now()) / 1000.0)
        window = [replace(held, param1=float(int(left_s + 0.999))), self.speed_item, *items]
        self.vehicle.upload_mission(window)
        self.vehicle.set_current(0)
        self.on_board = [replace(item, seq=i) for i, item in enumerate(window)]
        self.compactions += 1
        return len(window) - 1

    def restart_at(self, index: int) -> None:
        """The vehicle ended its list before the waypoint came: send it on from `index`."""
        self.vehicle.start_mission(from_seq=index)

    @property
    def resends(self) -> int:
        return self.vehicle.protocol.resends
