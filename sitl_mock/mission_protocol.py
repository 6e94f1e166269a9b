"""The vehicle side of the MAVLink mission protocol (mission, fence and rally): what is shared.

`VehicleMissionProtocol` runs the transfers (one upload at a time, re-requests, timeouts, the items
judged and stored by the firmware, downloads) and leaves to its firmware's subclass what the
firmwares answer differently: `sitl_mock.mission_protocol_ardupilot` and
`sitl_mock.mission_protocol_px4`; a firmware names its own (`Firmware.mission_protocol`).
Items are decoded and encoded by the codec the ground station uses (`uavmon.mavlink.codec`).

Both keep the previous list until an upload completes (PX4 writes to the inactive dataman
slot). Real ArduPilot truncates and overwrites in place as items arrive; that is available
as `truncating_upload=True` for ground stations that want to be tested against it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, ClassVar, Protocol

from sitl_mock.clock import SimClock, Timer
from sitl_mock.firmware import SEV_CRITICAL, SEV_INFO, SEV_WARNING
from sitl_mock.mission_store import MissionStore
from sitl_mock.transport import Peer
from uavmon.mavlink.codec import ACCEPTED, DENIED, ERROR, UNSUPPORTED, item_from_message, item_message
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

if TYPE_CHECKING:
    from sitl_mock.firmware import Firmware

__all__ = ["SEV_CRITICAL", "SEV_INFO", "SEV_WARNING", "MissionHost", "Upload", "VehicleMissionProtocol"]
LISTS = (MissionType.MISSION, MissionType.FENCE, MissionType.RALLY)


class MissionHost(Protocol):
    """What the protocol needs from the vehicle around it."""

    flavour: Firmware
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


def is_mavlink1(msg: mavlink.MAVLink_message) -> bool:
    buf = getattr(msg, "_msgbuf", b"")
    return bool(buf) and buf[0] == mavlink.PROTOCOL_MARKER_V1


class VehicleMissionProtocol:
    """Answers mission messages for one vehicle; `update()` runs its timers. A firmware's
    subclass fills in the answers marked "the firmware's" below."""

    # The firmware's words and habits.
    unknown_list_result: ClassVar[int]  # MISSION_ACK for a mission_type it does not know
    lists_need_mavlink2: ClassVar[bool] = False  # fence and rally over MAVLink 2 only
    plan_received_text: ClassVar[str | None] = None  # said after a mission upload completes
    invalid_item_text: ClassVar[str | None] = None  # said when an item is refused
    abort_severity: ClassVar[int] = SEV_WARNING
    same_list_is_no_change: ClassVar[bool] = False  # PX4 compares checksums
    count_before_beyond_error: ClassVar[bool] = False  # a request past the end: MISSION_COUNT too
    can_truncate_upload: ClassVar[bool] = False  # ArduPilot writes in place (truncating_upload)

    def __init__(self, host: MissionHost, store: MissionStore, *, truncating_upload: bool = False,
                 rerequest_floor_s: float = 0.2, timeout_floor_s: float = 3.0) -> None:
        self.host = host
        self.store = store
        self.flavour = host.flavour
        self.truncating_upload = truncating_upload and self.can_truncate_upload
        self.rerequest_floor_s = rerequest_floor_s
        self.timeout_floor_s = timeout_floor_s
        self.upload: Upload | None = None
        self.last_completed: tuple[int, int, int, int] | None = None  # (sysid, compid, type, last seq)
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

    # ----------------------------------------------------------------- the firmware's answers
    def _count(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        """MISSION_COUNT for a known list, addressed to us: start an upload, or refuse."""
        raise NotImplementedError

    def _item_fits(self, peer: Peer, msg: mavlink.MAVLink_message, up: Upload, mission_type: int) -> bool:
        """Whether an item that arrived during `up` is the one asked for (else answered here)."""
        raise NotImplementedError

    def _item_outside_transfer(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        """An item when no upload runs (ArduPilot ignores it)."""

    def _may_list(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int,
                  items: list[MissionItem]) -> bool:
        """Whether MISSION_REQUEST_LIST is answered with a MISSION_COUNT (else answered here)."""
        raise NotImplementedError

    def _may_send_item(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> bool:
        """Whether a MISSION_REQUEST(_INT) is answered with an item (else answered here)."""
        raise NotImplementedError

    def _current_flag(self, item: MissionItem, executing: int | None) -> int:
        """The `current` a downloaded mission item carries."""
        raise NotImplementedError

    def _clear_refused(self, peer: Peer, msg: mavlink.MAVLink_message, kinds: list[int]) -> bool:
        """Whether MISSION_CLEAR_ALL is refused while an upload runs (answered here)."""
        raise NotImplementedError

    def _timed_out(self, up: Upload) -> None:
        """An upload went silent for the firmware's transfer timeout."""
        raise NotImplementedError

    def _on_partial(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        """MISSION_WRITE_PARTIAL_LIST (PX4 has no handler for it)."""

    def _on_ack(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        """MISSION_ACK from a ground station (ArduPilot reads none outside an upload)."""

    # ----------------------------------------------------------------- helpers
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
        if mission_type not in LISTS:
            self._ack_to(peer, msg, self.unknown_list_result, mission_type)
            return None
        if mission_type != MissionType.MISSION and is_mavlink1(msg) and self.lists_need_mavlink2:
            self.host.statustext("Need mavlink2 for item transfer", SEV_WARNING)
            self._ack_to(peer, msg, UNSUPPORTED, mission_type)
            return None
        return mission_type

    def list_for_download(self, mission_type: int) -> list[MissionItem]:
        return self.store.items(mission_type)

    def _same_partner(self, msg: mavlink.MAVLink_message) -> bool:
        up = self.upload
        return up is not None and (msg.get_srcSystem(), msg.get_srcComponent()) == (up.sysid, up.compid)

    def _say_plan_received(self, mission_type: int) -> None:
        if mission_type == MissionType.MISSION and self.plan_received_text:
            self.host.statustext(self.plan_received_text)

    # ----------------------------------------------------------------- upload
    def _on_count(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = self._mission_type_ok(peer, msg)
        if mission_type is not None:
            self._count(peer, msg, mission_type)

    def _empty_list(self, mission_type: int) -> list[MissionItem]:
        """What a cleared list holds: nothing, or ArduPilot's home."""
        home_kept = mission_type == MissionType.MISSION and self.flavour.home_at_seq0
        return [self.host.home_item()] if home_kept else []

    def _finish_upload_empty(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        self._commit(mission_type, self._empty_list(mission_type), None, None)
        self._ack_to(peer, msg, ACCEPTED, mission_type)
        self._say_plan_received(mission_type)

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
        elif self._item_fits(peer, msg, up, mission_type):
            self._accept_item(up, item_from_message(msg))

    def _abort(self, up: Upload, result: int, text: str | None) -> None:
        if text:
            self.host.statustext(text, self.abort_severity)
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
            result = self.flavour.check_item(item, up.mission_type, up.last, on_board)
            if result != ACCEPTED:
                self._abort(up, result, self.invalid_item_text)
                return
            refusal = self.host.limit_check(item, up.mission_type)
            if refusal is not None:
                self._abort(up, DENIED, refusal)
                return
            if item.current and up.mission_type == MissionType.MISSION:
                up.current = seq
            item = self.flavour.stored_form(replace(item, mission_type=up.mission_type))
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
        if not (self.same_list_is_no_change and unchanged):
            self._commit(up.mission_type, items, up.current, changed)
        self.last_completed = (up.sysid, up.compid, up.mission_type, up.last)
        self._ack(up.peer, up.sysid, up.compid, ACCEPTED, up.mission_type)
        self._say_plan_received(up.mission_type)  # queued by the firmware: SITL sends it after the ACK

    def _commit(self, mission_type: int, items: list[MissionItem], current: int | None,
                changed: tuple[int, int] | None) -> None:
        renumbered = [replace(item, seq=i) for i, item in enumerate(items)]
        self.store.replace(mission_type, renumbered)
        self.host.mission_committed(mission_type, renumbered, current, changed)

    # ----------------------------------------------------------------- download
    def _on_request_list(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = self._mission_type_ok(peer, msg)
        if mission_type is None:
            return
        items = self.list_for_download(mission_type)
        if self._may_list(peer, msg, mission_type, items):
            self.host.send(peer, mavlink.MAVLink_mission_count_message(
                msg.get_srcSystem(), msg.get_srcComponent(), len(items), mission_type))

    def _on_request(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = getattr(msg, "mission_type", 0)
        as_int = msg.get_msgId() == mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT
        if not self._may_send_item(peer, msg, mission_type):
            return
        items = self.list_for_download(mission_type)
        if msg.seq >= len(items):
            if self.count_before_beyond_error:
                self.host.send(peer, mavlink.MAVLink_mission_count_message(
                    msg.get_srcSystem(), msg.get_srcComponent(), len(items), mission_type))
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        item = items[msg.seq]
        current = 0 if item.mission_type != MissionType.MISSION else self._current_flag(
            item, self.host.executing_seq())
        self.host.send(peer, item_message(item, msg.get_srcSystem(), msg.get_srcComponent(),
                                          legacy=not as_int, current=current))

    # ----------------------------------------------------------------- clear / timers
    def _on_clear_all(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = getattr(msg, "mission_type", 0)
        kinds = list(MissionType) if mission_type == mavlink.MAV_MISSION_TYPE_ALL else [mission_type]
        if any(k not in LISTS for k in kinds):
            self._ack_to(peer, msg, ERROR, mission_type)
            return
        if self.upload is not None and self._clear_refused(peer, msg, kinds):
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
                self._timed_out(up)
            elif up.rerequest is not None and up.rerequest.expired():
                self._request(up)

    def next_wall_due(self) -> float:
        due = float("inf")
        if self.upload is not None:
            for timer in (self.upload.timeout, self.upload.rerequest):
                if timer is not None:
                    due = min(due, timer.wall_due())
        return due
