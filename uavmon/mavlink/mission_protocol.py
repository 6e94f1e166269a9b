"""The MAVLink mission protocol, ground-station side, in wire numbering.

Upload (full: MISSION_COUNT; partial: MISSION_WRITE_PARTIAL_LIST), download
(MISSION_REQUEST_LIST), clear (MISSION_CLEAR_ALL) and set-current (MISSION_SET_CURRENT), for
mission, fence and rally lists, as https://mavlink.io/en/services/mission.html describes:

* Every step has a wall-clock timeout (`item_timeout_s`, latency is real, see `deadline`)
  and at most `retries` (5) resends of *our* last message when nothing new arrives; a
  request for an item we already sent (the vehicle lost it, or a duplicate) is answered
  again at once, without waiting.
* The vehicle may ask with MISSION_REQUEST_INT or with the legacy MISSION_REQUEST
  (ArduPilot does); both get a MISSION_ITEM_INT, which keeps lat/lon exact.
* A NACK is not always the end: ArduPilot answers an out-of-order item with
  INVALID_SEQUENCE and then carries on requesting. So after a NACK we keep serving
  requests; only if none comes within the timeout does the NACK fail the transfer. NACKs
  that end a transfer by definition (NO_SPACE, DENIED, UNSUPPORTED, OPERATION_CANCELLED), and
  any NACK of the MISSION_COUNT itself, fail it at once.
* An ACCEPTED ack counts only once every item was sent (a stale ack from an earlier
  transfer is ignored). If the final ack never comes, the outcome is unknown and
  `MissionTransferFailed(stage="ack")` says so; the caller may settle it by reading back.

Errors number items as the caller does: `seq_offset` is subtracted (ArduPilot's home).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from uavmon.mavlink.deadline import Deadline
from uavmon.mavlink.errors import MissionTransferFailed
from uavmon.mavlink.link import Link
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

Progress = Callable[[int, int], None]

ACCEPTED = mavlink.MAV_MISSION_ACCEPTED
INVALID_SEQUENCE = mavlink.MAV_MISSION_INVALID_SEQUENCE
FINAL_NACKS = frozenset({mavlink.MAV_MISSION_NO_SPACE, mavlink.MAV_MISSION_DENIED,
                         mavlink.MAV_MISSION_UNSUPPORTED, mavlink.MAV_MISSION_OPERATION_CANCELLED})
_REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")


def result_name(code: int) -> str:
    """MAV_MISSION_RESULT by name, e.g. 'MAV_MISSION_NO_SPACE'."""
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {code}"


def type_name(mission_type: int) -> str:
    try:
        return MissionType(mission_type).name.lower()
    except ValueError:
        return f"type {mission_type}"


@dataclass(frozen=True)
class TransferSettings:
    """Per-step timeout (wall seconds) and the resend budget of each step."""

    item_timeout_s: float = 0.5
    retries: int = 5


def item_from_message(msg) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT (exact) or legacy MISSION_ITEM (float degrees)."""
    if msg.get_type() == "MISSION_ITEM":
        x, y = round(msg.x * 1e7), round(msg.y * 1e7)
    else:
        x, y = int(msg.x), int(msg.y)
    return MissionItem(seq=msg.seq, frame=msg.frame, command=msg.command, param1=msg.param1,
                       param2=msg.param2, param3=msg.param3, param4=msg.param4, x=x, y=y,
                       z=msg.z, current=msg.current, autocontinue=msg.autocontinue,
                       mission_type=getattr(msg, "mission_type", 0))


class MissionProtocol:
    """Mission transfers over one `Link` to its vehicle (wire seq numbers)."""

    def __init__(self, link: Link, settings: TransferSettings | None = None) -> None:
        self.link = link
        self.settings = settings or TransferSettings()

    # ---- helpers ----------------------------------------------------------------------

    def _target(self) -> tuple[int, int]:
        v = self.link.vehicle
        if v is None:
            raise MissionTransferFailed("mission transfer", "no vehicle connected")
        return v.sysid, v.compid

    def _subscribe(self, types: Sequence[str], mission_type: int | None):
        link = self.link

        def wanted(msg) -> bool:
            if not (link.from_vehicle(msg) and link.addressed_to_us(msg)):
                return False
            return mission_type is None or getattr(msg, "mission_type", 0) == mission_type

        return link.subscribe(types, wanted)

    def _send_item(self, item: MissionItem, wire_seq: int, mission_type: int) -> None:
        sysid, compid = self._target()
        self.link.send(self.link.mav.mission_item_int_encode(
            sysid, compid, wire_seq, item.frame, item.command, item.current, item.autocontinue,
            item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z,
            mission_type))

    # ---- upload -----------------------------------------------------------------------

    def upload(self, items: Sequence[MissionItem], mission_type: int, *, seq_offset: int = 0,
               progress: Progress | None = None) -> None:
        """Replace the vehicle's list of `mission_type` with `items` (wire order, seq 0..n-1)."""
        sysid, compid = self._target()
        count = len(items)

        def open_transfer() -> None:
            self.link.send(self.link.mav.mission_count_encode(sysid, compid, count, mission_type))

        self._serve(f"upload of {count - seq_offset} {type_name(mission_type)} items", open_transfer,
                    items, 0, mission_type, seq_offset, progress)

    def write_partial(self, start: int, items: Sequence[MissionItem], mission_type: int, *,
                      seq_offset: int = 0, progress: Progress | None = None) -> None:
        """Write `items` at wire seq start.. (MISSION_WRITE_PARTIAL_LIST; ArduPilot)."""
        sysid, compid = self._target()
        end = start + len(items) - 1

        def open_transfer() -> None:
            self.link.send(self.link.mav.mission_write_partial_list_encode(
                sysid, compid, start, end, mission_type))

        self._serve(f"partial write of {type_name(mission_type)} items "
                    f"{start - seq_offset}..{end - seq_offset}", open_transfer, items, start,
                    mission_type, seq_offset, progress)

    def _serve(self, operation: str, open_transfer: Callable[[], None],
               items: Sequence[MissionItem], first: int, mission_type: int, seq_offset: int,
               progress: Progress | None) -> None:
        """Answer the vehicle's requests for wire seqs first..first+len-1 until its ACK."""
        last = first + len(items) - 1
        settings = self.settings

        def fail(detail: str, stage: str, seq: int | None = None, result: int | None = None,
                 retries: int = 0) -> MissionTransferFailed:
            caller_seq = None if seq is None else seq - seq_offset
            return MissionTransferFailed(operation, detail, stage=stage, seq=caller_seq,
                                         result=None if result is None else result_name(result),
                                         retries=retries)

        with self._subscribe((*_REQUESTS, "MISSION_ACK"), mission_type) as sub:
            open_transfer()
            deadline = Deadline(settings.item_timeout_s)
            retries = 0
            highest_requested = first - 1  # highest seq the vehicle asked for so far
            last_sent: int | None = None
            pending_nack: int | None = None
            while True:
                msg = sub.get(deadline.wall_remaining())
                if msg is None:
                    if not deadline.expired():
                        continue
                    waiting_for = ("count" if last_sent is None else
                                   "ack" if last_sent == last and highest_requested == last
                                   else "item")
                    if pending_nack is not None and pending_nack != INVALID_SEQUENCE:
                        raise fail(f"the vehicle refused item {last_sent - seq_offset} with "
                                   f"{result_name(pending_nack)}", "item", last_sent,
                                   pending_nack, retries)
                    if retries >= settings.retries:
                        raise self._timeout_error(fail, waiting_for, last_sent, highest_requested,
                                                  seq_offset, retries)
                    retries += 1
                    if last_sent is None:
                        open_transfer()
                    else:
                        self._send_item(items[last_sent - first], last_sent, mission_type)
                    deadline.restart()
                    continue
                if msg.get_type() in _REQUESTS:
                    seq = msg.seq
                    if seq < first or seq > last:
                        if last_sent is None and first <= last:
                            continue  # a request left over from another transfer
                        raise fail(f"the vehicle asked for item {seq - seq_offset}, outside "
                                   f"{first - seq_offset}..{last - seq_offset}", "item", seq)
                    if seq > highest_requested + 1:
                        continue  # cannot skip ahead: stale or out of order
                    pending_nack = None
                    if seq > highest_requested:
                        highest_requested = seq
                        retries = 0
                        deadline.restart()
                        if progress is not None:
                            progress(seq - first, len(items))
                    self._send_item(items[seq - first], seq, mission_type)
                    last_sent = seq
                    continue
                # MISSION_ACK
                if msg.type == ACCEPTED:
                    if first > last or (last_sent == last and highest_requested == last):
                        if progress is not None:
                            progress(len(items), len(items))
                        return
                    continue  # stale: not every item was sent yet
                if last_sent == last and highest_requested == last and retries > 0:
                    # We resent the last item because its ACK did not come; a vehicle that
                    # already finished answers that with a NACK (ArduPilot: ERROR).
                    raise fail(f"no MISSION_ACK for the last item, and the vehicle answered its "
                               f"resend with {result_name(msg.type)}: the ACK may have been lost",
                               "ack", last_sent, msg.type, retries)
                if last_sent is None or msg.type in FINAL_NACKS:
                    stage = "count" if last_sent is None else "item"
                    where = "" if last_sent is None else f" at item {last_sent - seq_offset}"
                    raise fail(f"the vehicle answered {result_name(msg.type)}{where}", stage,
                               last_sent, msg.type, retries)
                pending_nack = msg.type

    @staticmethod
    def _timeout_error(fail, waiting_for: str, last_sent: int | None, highest: int,
                       seq_offset: int, retries: int) -> MissionTransferFailed:
        if waiting_for == "count":
            return fail(f"no request for the first item after {retries + 1} MISSION_COUNT sends",
                        "count", retries=retries)
        if waiting_for == "ack":
            return fail(f"no MISSION_ACK after the last item (sent {retries + 1} times); whether "
                        "the vehicle took the mission is unknown", "ack", last_sent,
                        retries=retries)
        return fail(f"no request for item {highest + 1 - seq_offset} after item "
                    f"{last_sent - seq_offset} was sent {retries + 1} times", "item", last_sent,
                    retries=retries)

    # ---- download ---------------------------------------------------------------------

    def request_count(self, mission_type: int, operation: str = "count") -> int:
        """How many items the vehicle has (MISSION_REQUEST_LIST, then an ACK to end it)."""
        sysid, compid = self._target()
        with self._subscribe(("MISSION_COUNT", "MISSION_ACK"), mission_type) as sub:
            count = self._request_list(sub, sysid, compid, mission_type, operation)
        self._send_ack(mission_type)
        return count

    def _exchange(self, sub, send: Callable[[], None], answer: Callable[[object, int], object]):
        """Send, wait for `answer(msg, attempt)` to return non-None; resend on timeout.

        Returns that value, or None once `retries` resends brought nothing. `answer` may
        raise to end the exchange (a NACK).
        """
        settings = self.settings
        for attempt in range(settings.retries + 1):
            send()
            deadline = Deadline(settings.item_timeout_s)
            while not deadline.expired():
                msg = sub.get(deadline.wall_remaining())
                if msg is not None:
                    value = answer(msg, attempt)
                    if value is not None:
                        return value
        return None

    def _request_list(self, sub, sysid: int, compid: int, mission_type: int, operation: str) -> int:
        def send() -> None:
            self.link.send(self.link.mav.mission_request_list_encode(sysid, compid, mission_type))

        def answer(msg, attempt: int) -> int | None:
            if msg.get_type() == "MISSION_COUNT":
                return int(msg.count)
            if msg.type != ACCEPTED:
                raise MissionTransferFailed(operation, f"the vehicle answered "
                                            f"{result_name(msg.type)} to the list request",
                                            stage="list", result=result_name(msg.type),
                                            retries=attempt)
            return None

        count = self._exchange(sub, send, answer)
        if count is None:
            raise MissionTransferFailed(operation, f"no MISSION_COUNT after "
                                        f"{self.settings.retries + 1} MISSION_REQUEST_LIST sends",
                                        stage="list", retries=self.settings.retries)
        return count

    def download(self, mission_type: int, *, seq_offset: int = 0,
                 progress: Progress | None = None) -> list[MissionItem]:
        """The vehicle's whole list of `mission_type`, in wire numbering."""
        sysid, compid = self._target()
        operation = f"download of the {type_name(mission_type)}"
        types = ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK")
        with self._subscribe(types, mission_type) as sub:
            count = self._request_list(sub, sysid, compid, mission_type, operation)
            items: list[MissionItem] = []
            for seq in range(count):
                items.append(self._fetch(sub, sysid, compid, seq, count, mission_type,
                                         operation, seq_offset))
                if progress is not None:
                    progress(seq + 1, count)
        self._send_ack(mission_type)
        return items

    def _fetch(self, sub, sysid: int, compid: int, seq: int, count: int, mission_type: int,
               operation: str, seq_offset: int) -> MissionItem:
        def send() -> None:
            self.link.send(self.link.mav.mission_request_int_encode(sysid, compid, seq,
                                                                    mission_type))

        def answer(msg, attempt: int) -> MissionItem | None:
            mtype = msg.get_type()
            if mtype in ("MISSION_ITEM_INT", "MISSION_ITEM"):
                return item_from_message(msg) if msg.seq == seq else None  # else a duplicate
            if mtype == "MISSION_ACK" and msg.type not in (ACCEPTED, INVALID_SEQUENCE):
                raise MissionTransferFailed(
                    operation, f"the vehicle answered {result_name(msg.type)} to the request "
                    f"for item {seq - seq_offset} of {count - seq_offset}", stage="item",
                    seq=seq - seq_offset, result=result_name(msg.type), retries=attempt)
            return None

        item = self._exchange(sub, send, answer)
        if item is None:
            raise MissionTransferFailed(operation, f"no item {seq - seq_offset} after "
                                        f"{self.settings.retries + 1} requests", stage="item",
                                        seq=seq - seq_offset, retries=self.settings.retries)
        return item

    def cancel(self, mission_type: int) -> None:
        """Tell the vehicle we abandon a transfer (MISSION_ACK OPERATION_CANCELLED)."""
        sysid, compid = self._target()
        self.link.send(self.link.mav.mission_ack_encode(
            sysid, compid, mavlink.MAV_MISSION_OPERATION_CANCELLED, mission_type))

    def _send_ack(self, mission_type: int) -> None:
        sysid, compid = self._target()
        self.link.send(self.link.mav.mission_ack_encode(sysid, compid, ACCEPTED, mission_type))

    # ---- clear and set current --------------------------------------------------------

    def clear(self, mission_type: int) -> None:
        """MISSION_CLEAR_ALL, retried until the vehicle ACKs it."""
        sysid, compid = self._target()
        operation = f"clear of the {type_name(mission_type)}"

        def send() -> None:
            self.link.send(self.link.mav.mission_clear_all_encode(sysid, compid, mission_type))

        def answer(msg, attempt: int) -> bool:
            if msg.type != ACCEPTED:
                raise MissionTransferFailed(operation, f"the vehicle answered "
                                            f"{result_name(msg.type)}", stage="clear",
                                            result=result_name(msg.type), retries=attempt)
            return True

        with self._subscribe(("MISSION_ACK",), mission_type) as sub:
            if self._exchange(sub, send, answer) is None:
                raise MissionTransferFailed(operation, f"no MISSION_ACK after "
                                            f"{self.settings.retries + 1} MISSION_CLEAR_ALL sends",
                                            stage="clear", retries=self.settings.retries)

    def set_current_message(self, wire_seq: int, *, seq_offset: int = 0) -> None:
        """MISSION_SET_CURRENT, retried until MISSION_CURRENT reports `wire_seq`."""
        sysid, compid = self._target()
        link = self.link

        def send() -> None:
            link.send(link.mav.mission_set_current_encode(sysid, compid, wire_seq))

        with link.subscribe(("MISSION_CURRENT",), link.from_vehicle) as sub:
            if self._exchange(sub, send, lambda msg, _a: True if msg.seq == wire_seq else None):
                return
        raise MissionTransferFailed("set current item", f"the vehicle did not report item "
                                    f"{wire_seq - seq_offset} as current after "
                                    f"{self.settings.retries + 1} MISSION_SET_CURRENT sends",
                                    stage="set-current", seq=wire_seq - seq_offset,
                                    retries=self.settings.retries)
