"""MissionTransfers as callers see them, whatever the autopilot: upload, download, clear, append.

Callers give and get items numbered 0..n-1 with no home item. For ArduPilot the mission
list carries home at seq 0: uploads put one there (the vehicle's home if known) and
downloads strip it (returned apart as `MissionDownload.home`).

Never a half mission the caller believes is on board:

* PX4 (and a conformant generic vehicle) applies an upload only once complete, so a failed
  upload leaves its previous mission in place.
* ArduPilot writes *mission* and *rally* items into storage as they arrive (fence uploads
  are staged). So before an upload to ArduPilot we make sure we know its current list
  (from this session's last transfer, checked against MISSION_CURRENT.total, or by
  downloading it), and if the upload fails after the vehicle may have started writing, we
  upload that previous list back. The error then says whether the restore worked.
* If the final ACK is lost the outcome is unknown: a read-back settles it.
* `verify=True` downloads what was uploaded and compares it item by item with what the
  vehicle's firmware stores of it (`uavmon.mavlink.storage.stored_form`, measured on SITL:
  ArduPilot drops a copter waypoint's radius and yaw, keeps altitudes in whole centimetres,
  returns commands without a location in frame 0): every field it keeps must match at the
  wire's float32 precision (NaN equals NaN); frames that mean the same (3 and 6) are equal.

Appending: ArduPilot takes MISSION_WRITE_PARTIAL_LIST, one new item per write (it accepts
end_index at most equal to its current count), without touching the items before (a write
whose ACK was lost is settled by reading the count and that one item back); PX4 has no
partial writes, so the whole mission is uploaded again with the `current` flag on the item it
is flying, so it carries on from there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from uavmon.mavlink.codec import plain_frame
from uavmon.mavlink.commands import Commands
from uavmon.mavlink.deadline import wall_now
from uavmon.mavlink.errors import CommandRejected, LinkTimeout, MissionTransferFailed
from uavmon.mavlink.flavour import Flavour
from uavmon.mavlink.mission_protocol import MissionProtocol, Progress, type_name
from uavmon.mavlink.storage import f32, stored_form
from uavmon.mavlink.telemetry import Telemetry
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import CMD_NAV_WAYPOINT, FRAME_GLOBAL, MissionItem, MissionType

STALE_MARGIN_S = 0.5  # a MISSION_CURRENT this long after our transfer reflects it
PARTIAL_WRITE_ATTEMPTS = 3  # a timed-out append is tried this often in all
REASON_GRACE_S = 0.3  # how long a refusal's explanation may trail the refusal


@dataclass(frozen=True)
class MissionDownload:
    """A list read from the vehicle: `items` numbered from 0, and ArduPilot's home item."""

    items: list[MissionItem]
    home: MissionItem | None = None


def _same_float(a: float, b: float) -> bool:
    a32, b32 = f32(a), f32(b)
    if math.isnan(a32) or math.isnan(b32):
        return math.isnan(a32) and math.isnan(b32)
    return a32 == b32


def item_difference(sent: MissionItem, got: MissionItem, flavour: Flavour | None = None) -> str | None:
    """The first field in which `got` differs from what the vehicle stores of `sent`
    (None if they are the same on the wire).

    What is expected is `stored_form(sent)` for the flavour's storage model: a field the
    firmware does not keep is expected as the firmware returns it (0), a field it keeps must
    match exactly. Without a flavour, items are compared as sent.
    """
    kind = (flavour or Flavour()).storage_kind
    expected = stored_form(sent, kind)
    if expected.command != got.command:
        return f"command: sent {sent.command}, vehicle has {got.command}"
    if plain_frame(expected.frame) != plain_frame(got.frame):
        return _what("frame", sent.frame, expected.frame, got.frame)
    for name in ("x", "y"):
        if getattr(expected, name) != getattr(got, name):
            return _what(name, getattr(sent, name), getattr(expected, name), getattr(got, name))
    for name in ("param1", "param2", "param3", "param4", "z"):
        if not _same_float(getattr(expected, name), getattr(got, name)):
            return _what(name, getattr(sent, name), getattr(expected, name), getattr(got, name))
    return None


def _what(name: str, sent: float, expected: float, got: float) -> str:
    """'param2: sent 2.0, vehicle has 0.0' (and what it should have kept, if not that)."""
    same = sent == expected or (isinstance(sent, float) and math.isnan(sent)
                                and isinstance(expected, float) and math.isnan(expected))
    kept = "" if same else f" (it keeps {expected!r})"
    return f"{name}: sent {sent!r}{kept}, vehicle has {got!r}"


def list_difference(sent: Sequence[MissionItem], got: Sequence[MissionItem],
                    flavour: Flavour | None = None) -> tuple[int, str] | None:
    """(index, what) of the first difference between two lists, or None if they match."""
    for index, (a, b) in enumerate(zip(sent, got, strict=False)):
        diff = item_difference(a, b, flavour)
        if diff is not None:
            return index, diff
    if len(sent) != len(got):
        return min(len(sent), len(got)), f"count: sent {len(sent)} items, vehicle has {len(got)}"
    return None


def _for_wire(items: Sequence[MissionItem], mission_type: int, start: int,
              current: int | None = None) -> list[MissionItem]:
    return [replace(item, seq=start + i, mission_type=mission_type,
                    current=1 if current == i else 0) for i, item in enumerate(items)]


def _without_home(progress: Progress | None, offset: int) -> Progress | None:
    """Progress in caller items: the home item in front is not counted."""
    if progress is None or not offset:
        return progress
    return lambda done, total: progress(max(0, done - offset), max(0, total - offset))


class MissionTransfers:
    """Flavour-neutral mission lists on one vehicle (see the module docstring)."""

    def __init__(self, protocol: MissionProtocol, commands: Commands, telemetry: Telemetry,
                 flavour: Flavour) -> None:
        self.protocol = protocol
        self.commands = commands
        self.telemetry = telemetry
        self.flavour = flavour
        self._known: dict[int, tuple[list[MissionItem], float]] = {}

    # ---- what is on board -------------------------------------------------------------

    def known(self, mission_type: int = MissionType.MISSION) -> list[MissionItem] | None:
        """What this session last put on / read from the vehicle, if still believed true.

        A MISSION_CURRENT that arrived well after that (so not one already on its way) and
        reports another total means someone else changed the mission: forget it.
        """
        entry = self._known.get(mission_type)
        if entry is None:
            return None
        items, since = entry
        if mission_type == MissionType.MISSION:
            total = self.telemetry.mission_total
            seen = self.telemetry.last_message_wall.get("MISSION_CURRENT")
            if (total is not None and seen is not None and seen - since > STALE_MARGIN_S
                    and total != len(items)):
                del self._known[mission_type]
                return None
        return list(items)

    def _remember(self, mission_type: int, items: Sequence[MissionItem]) -> None:
        self._known[mission_type] = (list(items), wall_now())

    def forget(self) -> None:
        """Drop what we believed was on board (the vehicle rebooted, for one)."""
        self._known.clear()

    def _known_or_download(self, mission_type: int) -> list[MissionItem]:
        items = self.known(mission_type)
        return items if items is not None else self.download(mission_type).items

    def _home_item(self, fallback: MissionItem | None) -> MissionItem:
        """ArduPilot's seq-0 item: the vehicle's own home if it reported one, else `fallback`
        (e.g. a file's home), else where it is now, else zeros (ArduPilot keeps its own)."""
        known = self.telemetry.home
        if known is not None:
            return MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=round(known.lat_deg * 1e7),
                               y=round(known.lon_deg * 1e7), z=known.alt_amsl_m)
        if fallback is not None:
            return replace(fallback, seq=0, current=0, mission_type=MissionType.MISSION)
        p = self.telemetry.position
        if p is not None:
            return MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=round(p.lat_deg * 1e7),
                               y=round(p.lon_deg * 1e7), z=p.alt_amsl_m - p.rel_alt_m)
        return MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT)

    def _wire(self, items: Sequence[MissionItem], mission_type: int, home: MissionItem | None,
              current: int | None = None) -> list[MissionItem]:
        offset = self.flavour.home_offset(mission_type)
        wire = _for_wire(items, mission_type, offset, current)
        return [self._home_item(home), *wire] if offset else wire

    # ---- transfers --------------------------------------------------------------------

    def download(self, mission_type: int = MissionType.MISSION, *,
                 progress: Progress | None = None) -> MissionDownload:
        """Read the vehicle's list of `mission_type` (caller numbering, home apart)."""
        offset = self.flavour.home_offset(mission_type)
        wire = self.protocol.download(mission_type, seq_offset=offset,
                                      progress=_without_home(progress, offset))
        home = wire[0] if offset and wire else None
        items = [replace(item, seq=i) for i, item in enumerate(wire[offset:])]
        self._remember(mission_type, items)
        return MissionDownload(items, home)

    def upload(self, items: Sequence[MissionItem], mission_type: int = MissionType.MISSION, *,
               verify: bool = False, home: MissionItem | None = None, current: int | None = None,
               restore_on_failure: bool = True, progress: Progress | None = None) -> None:
        """Replace the vehicle's list of `mission_type` with `items`.

        `current` marks the item the vehicle should fly next (PX4 honours it on upload);
        `home` is ArduPilot's seq-0 item if the vehicle has not reported its home.
        Raises `MissionTransferFailed` whose `vehicle_state` says what is on board.
        """
        offset = self.flavour.home_offset(mission_type)
        wire = self._wire(items, mission_type, home, current)
        in_place = self.flavour.writes_in_place(mission_type)
        previous = None
        if in_place and restore_on_failure:
            try:
                previous = self._known_or_download(mission_type)
            except MissionTransferFailed as failure:
                raise MissionTransferFailed(
                    f"upload of {len(items)} {type_name(mission_type)} items",
                    f"reading the vehicle's {type_name(mission_type)} first, to put it back if the "
                    f"upload fails, did not work ({failure})", stage="count",
                    vehicle_state=f"the vehicle kept its previous {type_name(mission_type)}") from None
        self._known.pop(mission_type, None)
        started = self.telemetry.link.clock.now_s()
        try:
            self.protocol.upload(wire, mission_type, seq_offset=offset,
                                 progress=_without_home(progress, offset))
        except MissionTransferFailed as failure:
            if failure.stage == "ack" and self._matches_on_board(items, mission_type):
                return  # the ACK was lost, the mission arrived
            if failure.stage == "item":
                self.protocol.cancel(mission_type)  # the vehicle may still wait for items: end it
            # A refusal's STATUSTEXT ("Only 650 items are supported") comes beside its NACK,
            # and may trail it; a transfer that timed out cites all it heard meanwhile.
            said = (self.telemetry.reason_for_refusal(REASON_GRACE_S) if failure.result
                    else self.telemetry.reason_since(started))
            raise self._after_failure(failure, mission_type, in_place, previous, home, said) from None
        except KeyboardInterrupt:
            # Ctrl-C half-way: end the vehicle's side of the transfer, put back what was
            # there if the vehicle wrote items in place, and say what it now holds.
            self.protocol.cancel(mission_type)
            interrupted = MissionTransferFailed(f"upload of {len(items)} {type_name(mission_type)} items",
                                                "interrupted", stage="item")
            raise self._after_failure(interrupted, mission_type, in_place, previous, home, None) from None
        self._remember(mission_type, [replace(item, seq=i) for i, item in enumerate(wire[offset:])])
        if verify:
            self.verify(items, mission_type)

    def _matches_on_board(self, items: Sequence[MissionItem], mission_type: int) -> bool:
        try:
            return list_difference(items, self.download(mission_type).items, self.flavour) is None
        except MissionTransferFailed:
            return False

    def _write_range(self, wire_items: Sequence[MissionItem], mission_type: int, offset: int) -> None:
        """One partial write of consecutive items, settled and retried: a lost ACK is settled
        by reading them back; a write that timed out (no NACK) is sent again, which is
        harmless since it writes the same items at the same indices."""
        for attempt in range(PARTIAL_WRITE_ATTEMPTS):
            try:
                self.protocol.write_partial(wire_items[0].seq, list(wire_items), mission_type,
                                            seq_offset=offset, ack_resends=1)
                return
            except MissionTransferFailed as failure:
                if failure.stage == "ack" and self._landed(wire_items, mission_type, offset):
                    return
                if failure.result is not None or attempt == PARTIAL_WRITE_ATTEMPTS - 1 or \
                        not self.telemetry.link.vehicle_connected:
                    raise

    def _landed(self, wire_items: Sequence[MissionItem], mission_type: int, offset: int) -> bool:
        """After a partial write whose ACK was lost: are the items there, and nothing after
        them? (Reads the count and those items, not the whole list.)"""
        seqs = [item.seq for item in wire_items]
        try:
            count, got = self.protocol.read_items(mission_type, seqs, seq_offset=offset)
        except MissionTransferFailed:
            return False  # e.g. DENIED: the vehicle is still waiting for the item
        return (count == seqs[-1] + 1 and len(got) == len(wire_items)
                and all(item_difference(a, b, self.flavour) is None
                        for a, b in zip(wire_items, got, strict=True)))

    def _after_failure(self, failure: MissionTransferFailed, mission_type: int, in_place: bool,
                       previous: list[MissionItem] | None, home: MissionItem | None,
                       said: str | None) -> MissionTransferFailed:
        name = type_name(mission_type)
        untouched = failure.stage == "count"  # refused, or never asked for an item
        if not in_place or untouched:
            state = f"the vehicle kept its previous {name}"
            if not in_place and not untouched:
                state += f" ({self.flavour.name} applies an upload only once it is complete)"
            elif untouched and failure.result is None:
                state += " (it never asked for an item)"
        elif previous is None:
            state = (f"the vehicle's {name} may now be incomplete ({self.flavour.name} writes items "
                     "as they arrive); clear it or upload again before flying")
        else:
            state = self._restore(previous, mission_type, home)
        detail = str(failure).split(" failed: ", 1)[-1]
        if said:
            detail += f" (the vehicle said: {said})"
        return MissionTransferFailed(failure.operation, detail, stage=failure.stage, seq=failure.seq,
                                     result=failure.result, retries=failure.retries,
                                     vehicle_state=state)

    def _restore(self, previous: list[MissionItem], mission_type: int,
                 home: MissionItem | None) -> str:
        name = type_name(mission_type)
        offset = self.flavour.home_offset(mission_type)
        incomplete = (f"the vehicle's {name} is now INCOMPLETE ({self.flavour.name} writes items as "
                      f"they arrive) and restoring the previous {len(previous)} items")
        try:
            self.protocol.upload(self._wire(previous, mission_type, home), mission_type,
                                 seq_offset=offset)
        except MissionTransferFailed as again:
            if again.stage != "ack" or not self._matches_on_board(previous, mission_type):
                return f"{incomplete} failed too ({again}); clear it or upload again before flying"
        else:
            # A late frame of the failed upload may have slipped into the restore: read it back.
            if not self._matches_on_board(previous, mission_type):
                return (f"{incomplete} could not be confirmed by reading it back; clear it or "
                        "upload again before flying")
        self._remember(mission_type, previous)
        return f"the previous {name} ({len(previous)} items) was restored on the vehicle and read back"

    def verify(self, items: Sequence[MissionItem], mission_type: int = MissionType.MISSION) -> None:
        """Read back and compare with `items`; `MissionTransferFailed(stage='verify')` if not."""
        got = self.download(mission_type).items
        diff = list_difference(items, got, self.flavour)
        if diff is not None:
            index, what = diff
            raise MissionTransferFailed(f"verification of the {type_name(mission_type)}",
                                        f"read-back differs at item {index}: {what}",
                                        stage="verify", seq=index,
                                        vehicle_state="the vehicle holds what it sent back")

    def clear(self, mission_type: int = MissionType.MISSION) -> None:
        self.protocol.clear(mission_type)
        self._remember(mission_type, [])

    def set_current(self, seq: int) -> None:
        """Make mission item `seq` (caller numbering) the one the vehicle flies next."""
        wire_seq = seq + self.flavour.home_offset(MissionType.MISSION)
        offset = wire_seq - seq
        try:
            self.commands.long(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, [wire_seq], retries=2)
            return
        except CommandRejected as rejected:
            if rejected.result != "MAV_RESULT_UNSUPPORTED":
                raise MissionTransferFailed("set current item", str(rejected), stage="set-current",
                                            seq=seq, result=rejected.result) from None
        except LinkTimeout:
            pass  # older firmware: fall back to the MISSION_SET_CURRENT message
        self.protocol.set_current_message(wire_seq, seq_offset=offset)

    def append(self, items: Sequence[MissionItem], mission_type: int = MissionType.MISSION, *,
               progress: Progress | None = None,
               replace_last: MissionItem | None = None) -> list[MissionItem]:
        """Add `items` after the vehicle's current list; returns the whole list on board.

        `replace_last` also rewrites the last item on board, in the same partial write as
        the first new one (ArduCopter restarts the item it flies when the list behind it
        changes: the rewrite gives the restarted item the hold that is left of it)."""
        on_board = self._known_or_download(mission_type)
        if not items:
            return on_board
        offset = self.flavour.home_offset(mission_type)
        if self.flavour.partial_writes:
            for i, item in enumerate(items):
                wire_seq = offset + len(on_board)
                wire = _for_wire([item], mission_type, wire_seq)
                if i == 0 and replace_last is not None and on_board:
                    wire = [*_for_wire([replace_last], mission_type, wire_seq - 1), *wire]
                    on_board[-1] = replace(replace_last, seq=len(on_board) - 1, mission_type=mission_type)
                self._write_range(wire, mission_type, offset)
                on_board.append(replace(item, seq=len(on_board), mission_type=mission_type))
                self._remember(mission_type, on_board)
                if progress is not None:
                    progress(i + 1, len(items))
            return on_board
        if replace_last is not None and on_board:
            on_board[-1] = replace(replace_last, seq=len(on_board) - 1)
        current = self.telemetry.mission_current if mission_type == MissionType.MISSION else None
        combined = [*on_board, *items]
        self.upload(combined, mission_type, current=current, restore_on_failure=False,
                    progress=progress)
        return [replace(item, seq=i) for i, item in enumerate(combined)]
