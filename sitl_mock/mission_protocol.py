"""The vehicle side of the MAVLink mission protocol (mission, fence and rally), per flavour.

ArduPilot (`MissionItemProtocol.cpp`): one upload at a time per list; a second ground station
gets DENIED; items are asked for with the legacy MISSION_REQUEST; an out-of-order item gets an
INVALID_SEQUENCE NACK and the transfer goes on; re-requests every second; a transfer silent
for 8 s ends with OPERATION_CANCELLED and "Mission upload timeout"; the uploaded seq 0 is
ignored (home stays there); MISSION_WRITE_PARTIAL_LIST replaces or appends a range.

PX4 (`mavlink_mission.cpp`): MISSION_REQUEST_INT throughout, re-requested every 250 ms; an
out-of-order item is dropped silently (the re-request asks again); another ground station's
MISSION_COUNT gets MAV_MISSION_ERROR; a transfer silent for 5 s is abandoned with the
STATUSTEXT "Operation timeout" and no ACK; a duplicate last item after completion is ACKed
again; no partial writes.

Both keep the previous list until an upload completes (PX4 writes to the inactive dataman
slot). Real ArduPilot truncates and overwrites in place as items arrive; that is available
as `truncating_upload=True` for ground stations that want to be tested against it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol

from sitl_mock.clock import SimClock, Timer
from sitl_mock.flavour import Flavour
from sitl_mock.item_rules import check_item, stored_form
from sitl_mock.mission_store import MissionStore
from sitl_mock.readiness import mission_storage_limit
from sitl_mock.transport import Peer
from uavmon.mavlink.codec import (
    ACCEPTED,
    DENIED,
    ERROR,
    INVALID,
    INVALID_SEQUENCE,
    NO_SPACE,
    OPERATION_CANCELLED,
    UNSUPPORTED,
    item_from_message,
    item_message,
)
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

SEV_CRITICAL, SEV_WARNING, SEV_INFO = 2, 4, 6


class MissionHost(Protocol):
    """What the protocol needs from the vehicle around it."""

    flavour: Flavour
    clock: SimClock

    def send(self, peer: Peer, msg: mavlink.MAVLink_message) -> None: ...
    def statustext(self, text: str, severity: int = SEV_INFO) -> None: ...
    def limit_check(self, item: MissionItem, mission_type: int) -> str | None: ...
    def mission_committed(self, mission_type: int, items: list[MissionItem], current: int | None,
                          changed: tuple[int, int] | None) -> None: ...
    def executing_seq(self) -> int | None: ...
    def home_item(self) -> MissionItem: ...


@dataclass
class Upload:
    """One upload (or ArduPilot partial write) in progress."""

    peer: Peer
    sysid: int
    compid: int
    mission_type: int
    first: int
    last: int  # inclusive
    expected: int
    items: dict[int, MissionItem] = field(default_factory=dict)
    partial: bool = False
    current: int | None = None
    rerequest: Timer | None = None
    timeout: Timer | None = None


@dataclass
class Download:
    """PX4's SENDLIST state for one link (ArduPilot answers requests without state)."""

    peer: Peer
    sysid: int
    compid: int
    mission_type: int
    count: int
    next_seq: int = 0
    timeout: Timer | None = None


def is_mavlink1(msg: mavlink.MAVLink_message) -> bool:
    buf = getattr(msg, "_msgbuf", b"")
    return bool(buf) and buf[0] == mavlink.PROTOCOL_MARKER_V1


class MissionProtocol:
    """Answers mission messages for one vehicle; `update()` runs its timers."""

    def __init__(self, host: MissionHost, store: MissionStore, *, truncating_upload: bool = False,
                 rerequest_floor_s: float = 0.2, timeout_floor_s: float = 3.0) -> None:
        self.host = host
        self.store = store
        self.flavour = host.flavour
        self.truncating_upload = truncating_upload and self.flavour.name == "ardupilot"
        self.rerequest_floor_s = rerequest_floor_s
        self.timeout_floor_s = timeout_floor_s
        self.upload: Upload | None = None
        self.downloads: dict[int, Download] = {}  # PX4, by link index
        self.last_completed: tuple[int, int, int, int] | None = None  # PX4 duplicate-last-item re-ACK
        self.handlers: dict[int, Callable[[Peer, mavlink.MAVLink_message], None]] = {
            mavlink.MAVLINK_MSG_ID_MISSION_COUNT: self._on_count,
            mavlink.MAVLINK_MSG_ID_MISSION_ITEM: self._on_item,
            mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT: self._on_item,
            mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: self._on_request_list,
            mavlink.MAVLINK_MSG_ID_MISSION_REQUEST: self._on_request,
            mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT: self._on_request,
            mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: self._on_clear_all,
            mavlink.MAVLINK_MSG_ID_MISSION_ACK: self._on_ack,
            mavlink.MAVLINK_MSG_ID_MISSION_WRITE_PARTIAL_LIST: self._on_partial,
        }
        self.ensure_home()

    # ----------------------------------------------------------------- helpers
    @property
    def is_px4(self) -> bool:
        return self.flavour.name == "px4"

    def ensure_home(self) -> None:
        """ArduPilot's mission always has home at seq 0 (count 1 when 'empty')."""
        if not self.flavour.home_at_seq0:
            return
        items = self.store.items(MissionType.MISSION)
        home = self.host.home_item()
        if not items:
            self.store.lists[MissionType.MISSION] = [home]
        elif items[0] != home:
            self.store.lists[MissionType.MISSION] = [home, *items[1:]]

    def handles(self, msg_id: int) -> bool:
        return msg_id in self.handlers

    def handle(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        self.handlers[msg.get_msgId()](peer, msg)

    def _ack(self, peer: Peer, sysid: int, compid: int, result: int, mission_type: int) -> None:
        self.host.send(peer, mavlink.MAVLink_mission_ack_message(sysid, compid, result, mission_type))

    def _ack_to(self, peer: Peer, msg: mavlink.MAVLink_message, result: int, mission_type: int) -> None:
        self._ack(peer, msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type)

    def _for_us(self, msg: mavlink.MAVLink_message) -> bool:
        sysid = self.host.sysid  # type: ignore[attr-defined]
        target_sys = getattr(msg, "target_system", sysid)
        target_comp = getattr(msg, "target_component", 1)
        return target_sys in (sysid, 0) and target_comp in (1, 0, 190)

    def _timer(self, duration_s: float, floor_s: float) -> Timer:
        timer = Timer(self.host.clock, duration_s, floor_s)
        timer.start()
        return timer

    def _mission_type_ok(self, peer: Peer, msg: mavlink.MAVLink_message) -> int | None:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in (MissionType.MISSION, MissionType.FENCE, MissionType.RALLY):
            self._ack_to(peer, msg, UNSUPPORTED if not self.is_px4 else INVALID, mission_type)
            return None
        if mission_type != MissionType.MISSION and is_mavlink1(msg) and not self.is_px4:
            self.host.statustext("Need mavlink2 for item transfer", SEV_WARNING)
            self._ack_to(peer, msg, UNSUPPORTED, mission_type)
            return None
        return mission_type

    def list_for_download(self, mission_type: int) -> list[MissionItem]:
        return self.store.items(mission_type)

    # ----------------------------------------------------------------- upload
    def _on_count(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = self._mission_type_ok(peer, msg)
        if mission_type is None:
            return
        if self.is_px4:
            self._px4_count(peer, msg, mission_type)
        else:
            self._ardupilot_count(peer, msg, mission_type)

    def _same_partner(self, msg: mavlink.MAVLink_message) -> bool:
        up = self.upload
        return up is not None and (msg.get_srcSystem(), msg.get_srcComponent()) == (up.sysid, up.compid)

    def _ardupilot_count(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        up = self.upload
        if up is not None and up.mission_type == mission_type:
            if not self._same_partner(msg):
                self._ack_to(peer, msg, DENIED, mission_type)
                return
            self.upload = None  # the same GCS restarts its upload
        limit = mission_storage_limit(self.host, mission_type)  # 0 while booting
        if msg.count > limit:
            self._ack_to(peer, msg, NO_SPACE, mission_type)
            self.host.statustext(f"Only {limit} items are supported", SEV_WARNING)
            return
        if self.truncating_upload and mission_type == MissionType.MISSION:
            kept = self.store.items(mission_type)[: max(msg.count, 1)]
            self._commit(mission_type, kept, None, None)
        if msg.count == 0:
            self._finish_upload_empty(peer, msg, mission_type)
            return
        self._start_upload(peer, msg, mission_type, 0, msg.count - 1, partial=False)

    def _px4_count(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        up = self.upload
        if self.downloads.get(peer.link.index) is not None:
            self.host.statustext("WPM: IGN MISSION_COUNT: Busy", SEV_CRITICAL)
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        if up is not None:
            if not self._same_partner(msg) or up.peer.link is not peer.link:
                self._ack_to(peer, msg, ERROR, mission_type)
                return
            if up.expected == 0:  # our first request was lost: ask again
                self._touch(up)
                self._request(up)
                return
            self.host.statustext("WPM: REJ. CMD: Busy", SEV_CRITICAL)
            self._ack(up.peer, up.sysid, up.compid, ERROR, mission_type)
            return
        if msg.count > self.flavour.item_limits[mission_type]:
            self._ack_to(peer, msg, NO_SPACE, mission_type)
            return
        if msg.count == 0:
            self._finish_upload_empty(peer, msg, mission_type)
            return
        self._start_upload(peer, msg, mission_type, 0, msg.count - 1, partial=False)

    def _empty_list(self, mission_type: int) -> list[MissionItem]:
        """What a cleared list holds: nothing, or ArduPilot's home."""
        home_kept = mission_type == MissionType.MISSION and self.flavour.home_at_seq0
        return [self.host.home_item()] if home_kept else []

    def _finish_upload_empty(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        self._commit(mission_type, self._empty_list(mission_type), None, None)
        self._ack_to(peer, msg, ACCEPTED, mission_type)
        if mission_type == MissionType.MISSION and not self.is_px4:
            self.host.statustext("Flight plan received")

    def _start_upload(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int,
                      first: int, last: int, partial: bool) -> None:
        up = Upload(peer=peer, sysid=msg.get_srcSystem(), compid=msg.get_srcComponent(),
                    mission_type=mission_type, first=first, last=last, expected=first, partial=partial)
        up.timeout = self._timer(self.flavour.transfer_timeout_s, self.timeout_floor_s)
        self.upload = up
        self._request(up)

    def _touch(self, up: Upload) -> None:
        assert up.timeout is not None
        up.timeout.start()

    def _request(self, up: Upload) -> None:
        kind = (mavlink.MAVLink_mission_request_message if self.flavour.legacy_item_requests
                else mavlink.MAVLink_mission_request_int_message)
        req = kind(up.sysid, up.compid, up.expected, up.mission_type)
        self.host.send(up.peer, req)
        up.rerequest = self._timer(self.flavour.rerequest_s, self.rerequest_floor_s)

    def _on_item(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        up = self.upload
        mission_type = getattr(msg, "mission_type", 0)
        if up is None:
            self._item_outside_transfer(peer, msg, mission_type)
            return
        if self.is_px4:
            if not self._same_partner(msg):
                self.host.statustext("REJ. MIS ITEM: partner id mismatch", SEV_CRITICAL)
                return
            if mission_type != up.mission_type:
                self._ack(up.peer, up.sysid, up.compid, ERROR, up.mission_type)
                return
            self._touch(up)
            if msg.seq != up.expected:
                return  # PX4 drops it; the re-request asks again
        else:
            if mission_type != up.mission_type:
                return  # another list's protocol is idle (ArduPilot: no link, no answer)
            if msg.seq != up.expected:
                self._ack_to(peer, msg, INVALID_SEQUENCE, mission_type)
                return
            if not self._same_partner(msg):
                self._ack_to(peer, msg, DENIED, mission_type)
                return
        self._accept_item(up, item_from_message(msg))

    def _item_outside_transfer(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        if not self.is_px4:
            return  # ArduPilot ignores items when it is not receiving
        done = self.last_completed
        if done is not None and done == (msg.get_srcSystem(), msg.get_srcComponent(), mission_type, msg.seq):
            self._ack_to(peer, msg, ACCEPTED, mission_type)  # the GCS missed our ACK
            return
        self.host.statustext("IGN MISSION_ITEM: No transfer", SEV_CRITICAL)
        self._ack_to(peer, msg, ERROR, mission_type)

    def _abort(self, up: Upload, result: int, text: str | None) -> None:
        if text:
            self.host.statustext(text, SEV_CRITICAL if self.is_px4 else SEV_WARNING)
        self._ack(up.peer, up.sysid, up.compid, result, up.mission_type)
        self.upload = None

    def _accept_item(self, up: Upload, item: MissionItem) -> None:
        seq = item.seq
        ignored_home = (not up.partial and seq == 0 and up.mission_type == MissionType.MISSION
                        and self.flavour.home_at_seq0)
        if ignored_home:
            item = self.host.home_item()
        else:
            on_board = len(self.store.items(up.mission_type)) if up.partial else 0
            result = check_item(item, self.flavour, up.mission_type, up.last, on_board)
            if result != ACCEPTED:
                self._abort(up, result, "IGN MISSION_ITEM: Invalid item" if self.is_px4 else None)
                return
            refusal = self.host.limit_check(item, up.mission_type)
            if refusal is not None:
                self._abort(up, DENIED, refusal)
                return
            if item.current and up.mission_type == MissionType.MISSION:
                up.current = seq
            item = stored_form(replace(item, mission_type=up.mission_type), self.flavour)
        up.items[seq] = item
        if self.truncating_upload and up.mission_type == MissionType.MISSION:
            self._write_in_place(up.mission_type, seq, item)
        up.expected = seq + 1
        if up.expected > up.last:
            self._complete(up)
            return
        self._touch(up)
        self._request(up)

    def _write_in_place(self, mission_type: int, seq: int, item: MissionItem) -> None:
        items = list(self.store.items(mission_type))
        if seq < len(items):
            items[seq] = item
        else:
            items.append(item)
        self._commit(mission_type, items, None, (seq, seq))

    def _complete(self, up: Upload) -> None:
        self.upload = None
        if up.partial:
            items = list(self.store.items(up.mission_type))
            for seq in range(up.first, up.last + 1):
                if seq < len(items):
                    items[seq] = up.items[seq]
                else:
                    items.append(up.items[seq])
            changed: tuple[int, int] | None = (up.first, up.last)
        else:
            items = [up.items[s] for s in range(up.first, up.last + 1)]
            changed = None
        unchanged = [replace(i, seq=n) for n, i in enumerate(items)] == self.store.items(up.mission_type)
        if not (self.is_px4 and unchanged):  # PX4 compares checksums: the same list changes nothing
            self._commit(up.mission_type, items, up.current, changed)
        self.last_completed = (up.sysid, up.compid, up.mission_type, up.last)
        self._ack(up.peer, up.sysid, up.compid, ACCEPTED, up.mission_type)
        if up.mission_type == MissionType.MISSION and not self.is_px4:
            # queued by the firmware, so SITL sends it after the ACK
            self.host.statustext("Flight plan received")

    def _commit(self, mission_type: int, items: list[MissionItem], current: int | None,
                changed: tuple[int, int] | None) -> None:
        renumbered = [replace(item, seq=i) for i, item in enumerate(items)]
        self.store.replace(mission_type, renumbered)
        self.host.mission_committed(mission_type, renumbered, current, changed)

    def _on_partial(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = getattr(msg, "mission_type", 0)
        if not self.flavour.partial_writes:
            return  # PX4 has no handler for MISSION_WRITE_PARTIAL_LIST
        count = len(self.store.items(mission_type))
        start, end = msg.start_index, msg.end_index  # ArduPilot compares them unsigned: -1 is huge
        if start > count or end > count or end < start or start < 0:
            self.host.statustext("Flight plan update rejected", SEV_WARNING)
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        up = self.upload
        if up is not None and up.mission_type == mission_type and not self._same_partner(msg):
            self._ack_to(peer, msg, DENIED, mission_type)
            return
        self._start_upload(peer, msg, mission_type, start, end, partial=True)

    # ----------------------------------------------------------------- download
    def _on_request_list(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = self._mission_type_ok(peer, msg)
        if mission_type is None:
            return
        items = self.list_for_download(mission_type)
        if self.is_px4:
            current = self.downloads.get(peer.link.index)
            if current is not None and current.next_seq >= current.count:
                current = None  # all sent, the ACK was lost: a new list request may proceed
            sender = (msg.get_srcSystem(), msg.get_srcComponent())
            if current is not None and (current.mission_type != mission_type
                                        or (current.sysid, current.compid) != sender):
                self.host.statustext("Mission download request ignored, already active")
                return
            if self.upload is not None and self.upload.peer.link is peer.link:
                self.host.statustext("Mission download request ignored, already active")
                return
            dl = Download(peer=peer, sysid=msg.get_srcSystem(), compid=msg.get_srcComponent(),
                          mission_type=mission_type, count=len(items))
            dl.timeout = self._timer(self.flavour.transfer_timeout_s, self.timeout_floor_s)
            self.downloads[peer.link.index] = dl
        elif self.upload is not None and self.upload.mission_type == mission_type:
            self._ack_to(peer, msg, DENIED, mission_type)
            return
        self.host.send(peer, mavlink.MAVLink_mission_count_message(
            msg.get_srcSystem(), msg.get_srcComponent(), len(items), mission_type))

    def _on_request(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = getattr(msg, "mission_type", 0)
        as_int = msg.get_msgId() == mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT
        if self.upload is not None and not self.is_px4 and self.upload.mission_type == mission_type:
            self._ack_to(peer, msg, DENIED, mission_type)
            return
        items = self.list_for_download(mission_type)
        if self.is_px4 and not self._px4_download_step(peer, msg, mission_type):
            return
        if msg.seq >= len(items):
            if not self.is_px4:
                self.host.send(peer, mavlink.MAVLink_mission_count_message(
                    msg.get_srcSystem(), msg.get_srcComponent(), len(items), mission_type))
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        self.host.send(peer, self._item_message(items[msg.seq], msg, as_int))

    def _px4_download_step(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> bool:
        dl = self.downloads.get(peer.link.index)
        if dl is None:
            return False  # PX4 silently ignores requests outside a download
        if (msg.get_srcSystem(), msg.get_srcComponent()) != (dl.sysid, dl.compid):
            self.host.statustext("WPM: REJ. CMD: partner id mismatch", SEV_CRITICAL)
            return False
        if mission_type != dl.mission_type:
            return False
        assert dl.timeout is not None
        dl.timeout.start()
        if msg.seq == dl.next_seq and dl.next_seq < dl.count:
            dl.next_seq += 1
            return True
        if msg.seq == dl.next_seq - 1:
            return True
        del self.downloads[peer.link.index]
        self._ack_to(peer, msg, ERROR, mission_type)
        self.host.statustext("WPM: REJ. CMD: Req. WP was unexpected", SEV_CRITICAL)
        return False

    def _item_message(self, item: MissionItem, request: mavlink.MAVLink_message,
                      as_int: bool) -> mavlink.MAVLink_message:
        executing = self.host.executing_seq()
        if item.mission_type != MissionType.MISSION:
            current = 0
        elif self.is_px4:
            current = 1 if executing == item.seq else 0
        else:
            # ArduPilot compares the item's *command id* with the current nav index
            # (MissionItemProtocol_Waypoints::get_item); a ground station sees exactly that.
            current = 1 if item.command == (executing if executing is not None else 0xFFFF) else 0
        return item_message(item, request.get_srcSystem(), request.get_srcComponent(),
                            legacy=not as_int, current=current)

    def _on_ack(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self.is_px4:
            return
        dl = self.downloads.get(peer.link.index)
        if dl is not None and (msg.get_srcSystem(), msg.get_srcComponent()) == (dl.sysid, dl.compid):
            del self.downloads[peer.link.index]
            return
        up = self.upload
        if (up is not None and msg.type == OPERATION_CANCELLED and self._same_partner(msg)):
            self.upload = None  # the GCS gave up

    # ----------------------------------------------------------------- clear / timers
    def _on_clear_all(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = getattr(msg, "mission_type", 0)
        kinds = list(MissionType) if mission_type == 255 else [mission_type]
        if any(k not in (0, 1, 2) for k in kinds):
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        busy = self.upload is not None and (self.is_px4 or self.upload.mission_type in kinds)
        if busy:
            if self.is_px4:
                self.host.statustext("WPM: IGN CLEAR CMD: Busy", SEV_CRITICAL)
                return
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        for kind in kinds:
            self._commit(kind, self._empty_list(kind), None, None)
        self._ack_to(peer, msg, ACCEPTED, mission_type)

    def update(self) -> None:
        """Re-request lost items; abandon transfers that went silent."""
        up = self.upload
        if up is not None:
            assert up.timeout is not None
            if up.timeout.expired():
                self.upload = None
                if self.is_px4:
                    self.host.statustext("Operation timeout", SEV_CRITICAL)
                else:
                    self._ack(up.peer, up.sysid, up.compid, OPERATION_CANCELLED, up.mission_type)
                    self.host.statustext("Mission upload timeout", SEV_WARNING)
            elif up.rerequest is not None and up.rerequest.expired():
                self._request(up)
        for index, dl in list(self.downloads.items()):
            assert dl.timeout is not None
            if dl.timeout.expired():
                del self.downloads[index]
                if dl.next_seq < dl.count:
                    self.host.statustext("Operation timeout", SEV_CRITICAL)

    def next_wall_due(self) -> float:
        due = float("inf")
        if self.upload is not None:
            for timer in (self.upload.timeout, self.upload.rerequest):
                if timer is not None:
                    due = min(due, timer.wall_due())
        for dl in self.downloads.values():
            if dl.timeout is not None:
                due = min(due, dl.timeout.wall_due())
        return due
