"""The MAVLink mission protocol, ground-station side, in wire numbering.

Upload (full: MISSION_COUNT; partial: MISSION_WRITE_PARTIAL_LIST), download
(MISSION_REQUEST_LIST), clear (MISSION_CLEAR_ALL) and set-current (MISSION_SET_CURRENT), for
mission, fence and rally lists, as https://mavlink.io/en/services/mission.html describes:

* Every step has a wall-clock timeout (latency is real, see `deadline`) that follows the
  link's measured round trip (`resend_timer`: SRTT + 4 RTTVAR, doubled after each timeout,
  at least a floor, at most `item_timeout_s`, which is also the wait before any round trip
  was measured),
  and at most `retries` (5) resends of *our* last message when nothing new arrives; a
  request for an item we already sent (the vehicle lost it, or a duplicate) is answered
  again at once, without waiting. On a link that loses packets (measured, see
  `link_quality`) the budget grows up to `max_retries`, so that bad luck alone fails a step
  less than once in a million; a vehicle whose heartbeat is lost fails the step at once.
* The vehicle may ask with MISSION_REQUEST_INT or with the legacy MISSION_REQUEST
  (ArduPilot does); both get a MISSION_ITEM_INT, which keeps lat/lon exact.
* A NACK is not always the end: ArduPilot answers an out-of-order item with
  INVALID_SEQUENCE and then carries on requesting. So after a NACK we keep serving
  requests; only if none comes within the timeout does the NACK fail the transfer. Such a
  NACK of a copy of the item last asked for means the vehicle took it and its request for the
  next was lost: the next item goes at once, unasked (ArduPilot takes the item it expects,
  asked or not), once per item, instead of waiting out the vehicle's re-request. NACKs
  that end a transfer by definition (NO_SPACE, DENIED, UNSUPPORTED, OPERATION_CANCELLED), and
  any NACK of the MISSION_COUNT itself, fail it at once.
* An ACCEPTED ack counts only once every item was sent (a stale ack from an earlier
  transfer is ignored). If the final ack never comes, the outcome is unknown and
  `MissionTransferFailed(stage="ack")` says so; the caller may settle it by reading back.

Errors number items as the caller does: `seq_offset` is subtracted (ArduPilot's home).
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from uavmon.mavlink.codec import item_from_message, item_message, result_name
from uavmon.mavlink.deadline import Deadline
from uavmon.mavlink.errors import MissionTransferFailed
from uavmon.mavlink.link import Link
from uavmon.mavlink.link_quality import resend_budget
from uavmon.mavlink.resend_timer import Exchange
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

Progress = Callable[[int, int], None]
log = logging.getLogger("uavmon.mavlink")
DOWNLOAD_RESTARTS = 3

ACCEPTED = mavlink.MAV_MISSION_ACCEPTED
INVALID_SEQUENCE = mavlink.MAV_MISSION_INVALID_SEQUENCE
# NACKs a vehicle may send to a stray (duplicated, late) frame while the transfer goes on.
AMBIGUOUS_NACKS = frozenset({mavlink.MAV_MISSION_INVALID_SEQUENCE, mavlink.MAV_MISSION_ERROR})
FINAL_NACKS = frozenset({mavlink.MAV_MISSION_NO_SPACE, mavlink.MAV_MISSION_DENIED,
                         mavlink.MAV_MISSION_UNSUPPORTED, mavlink.MAV_MISSION_OPERATION_CANCELLED})
_REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")
BUSY_HOLD_S = 10.0  # vehicle seconds to wait out a transfer open on it (ArduPilot drops one after 8)
BUSY_HOLD_WALL_FLOOR_S = 4.0  # ...and at least this much wall time, whatever its clock
WAITS_KEPT = 10_000  # the most recent reply timeouts a protocol remembers (`waits`)


def type_name(mission_type: int) -> str:
    try:
        return MissionType(mission_type).name.lower()
    except ValueError:
        return f"type {mission_type}"


@dataclass(frozen=True)
class TransferSettings:
    """The per-step timeout (wall seconds) before the link's round trip is measured, and the
    most it may then be (`uavmon.mavlink.resend_timer`), and the resend budget of each step:
    `retries` on a clean link, up to `max_retries` on a lossy one (`uavmon.mavlink.link_quality`)."""

    item_timeout_s: float = 0.5
    retries: int = 5
    max_retries: int = 30
    step_failure: float = 1e-6


class MissionProtocol:
    """Mission transfers over one `Link` to its vehicle (wire seq numbers)."""

    def __init__(self, link: Link, settings: TransferSettings | None = None) -> None:
        self.link = link
        self.settings = settings or TransferSettings()
        self.resends = 0  # every resend after a timeout, over the protocol's life
        self.restarts = 0  # downloads started again after the vehicle abandoned them
        self.waits: deque[float] = deque(maxlen=WAITS_KEPT)  # each reply timeout used, in order
        self.expired: deque[float] = deque(maxlen=WAITS_KEPT)  # those that ran out (a resend)

    # ---- timing -----------------------------------------------------------------------

    @property
    def timer(self):
        """The link's round-trip estimator (shared with the link's commands)."""
        return self.link.resend_timer

    def _reply_deadline(self) -> Deadline:
        """A wall-clock wait for the vehicle's answer, as long as the link needs now."""
        wait = self.timer.timeout(self.settings.item_timeout_s)
        self.waits.append(wait)
        return Deadline(wait)

    def _timed_out(self, deadline: Deadline) -> None:
        """A reply wait ran out: remember it, and back the link's timer off."""
        self.expired.append(deadline.timeout_s)
        self.timer.back_off()

    # ---- helpers ----------------------------------------------------------------------

    def budget(self) -> int:
        """Resends one step may take now, given the loss measured on the link."""
        s = self.settings
        return resend_budget(s.retries, max(s.retries, s.max_retries), self.link.downlink.loss(),
                             s.step_failure)

    def loss_note(self) -> str:
        """', with N % of the vehicle's frames lost' when the link is measurably lossy."""
        loss = self.link.downlink.loss()
        return f", with {100 * loss:.0f} % of the vehicle's frames lost" if loss and loss >= 0.005 else ""

    def _check_vehicle(self, operation: str, stage: str, seq: int | None, retries: int) -> None:
        """A lost vehicle ends the step now: resending into silence only delays the news."""
        if not self.link.vehicle_connected:
            raise MissionTransferFailed(operation, "the vehicle's heartbeat was lost during the "
                                        "transfer", stage=stage, seq=seq, retries=retries)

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
        self.link.send(item_message(replace(item, seq=wire_seq, mission_type=mission_type),
                                    sysid, compid))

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
                      seq_offset: int = 0, progress: Progress | None = None,
                      ack_resends: int | None = None) -> None:
        """Write `items` at wire seq start.. (MISSION_WRITE_PARTIAL_LIST; ArduPilot).

        `ack_resends` caps the resends of the last item while its ACK does not come: a caller
        that can read the written items back cheaply settles a lost ACK sooner that way."""
        sysid, compid = self._target()
        end = start + len(items) - 1

        def open_transfer() -> None:
            self.link.send(self.link.mav.mission_write_partial_list_encode(
                sysid, compid, start, end, mission_type))

        self._serve(f"partial write of {type_name(mission_type)} items "
                    f"{start - seq_offset}..{end - seq_offset}", open_transfer, items, start,
                    mission_type, seq_offset, progress, ack_resends, copies_denied=True)

    def _serve(self, operation: str, open_transfer: Callable[[], None],
               items: Sequence[MissionItem], first: int, mission_type: int, seq_offset: int,
               progress: Progress | None, ack_resends: int | None = None,
               copies_denied: bool = False) -> None:
        """Answer the vehicle's requests for wire seqs first..first+len-1 until its ACK.

        `copies_denied`: a copy of our opener (resent, or duplicated by the link) that reaches
        the vehicle once it receives our list is DENIED (ArduPilot's partial write), which is
        no refusal of our items: after the vehicle asked, such a DENIED is ignored."""
        last = first + len(items) - 1

        def fail(detail: str, stage: str, seq: int | None = None, result: int | None = None,
                 retries: int = 0) -> MissionTransferFailed:
            caller_seq = None if seq is None else seq - seq_offset
            return MissionTransferFailed(operation, detail, stage=stage, seq=caller_seq,
                                         result=None if result is None else result_name(result),
                                         retries=retries)

        with self._subscribe((*_REQUESTS, "MISSION_ACK"), mission_type) as sub:
            # our last message and the vehicle's next step, timed from before each send: the
            # reply can only come after the datagram left, never before the clock started
            exchange = Exchange(self.timer)
            exchange.sent()
            open_transfer()
            deadline = self._reply_deadline()
            retries = 0
            newest = first - 1  # the newest seq the vehicle asked for (and we answered)
            pushed: int | None = None  # newest + 1, sent unasked after an INVALID_SEQUENCE
            pending_nack: int | None = None
            busy: Deadline | None = None  # the vehicle DENIED our opener: a transfer is open on it
            while True:
                msg = sub.get(deadline.wall_remaining())
                if msg is None:
                    if not deadline.expired():
                        continue
                    started = newest >= first
                    sent_last = last in (newest, pushed)
                    waiting_for = "count" if not started else "ack" if sent_last else "item"
                    if busy is not None and not started:
                        if busy.expired():
                            raise fail(f"the vehicle answered {result_name(mavlink.MAV_MISSION_DENIED)} "
                                       f"for {busy.describe()}: a transfer is open on it", "count",
                                       result=mavlink.MAV_MISSION_DENIED, retries=retries)
                        # It answers, so the link works: ask again without spending the budget.
                        self._timed_out(deadline)
                        exchange.sent()
                        open_transfer()
                        deadline = self._reply_deadline()
                        continue
                    if pending_nack not in (None, *AMBIGUOUS_NACKS):
                        raise fail(f"the vehicle refused item {newest - seq_offset} with "
                                   f"{result_name(pending_nack)}", "item", newest,
                                   pending_nack, retries)
                    self._check_vehicle(operation, waiting_for,
                                        newest - seq_offset if started else None, retries)
                    budget = self.budget()
                    if waiting_for == "ack" and ack_resends is not None:
                        budget = min(budget, ack_resends)
                    self._timed_out(deadline)
                    if retries >= budget:
                        raise self._timeout_error(fail, waiting_for, newest, seq_offset, retries,
                                                  pending_nack)
                    retries += 1
                    self.resends += 1
                    exchange.sent()
                    if started:
                        again = newest if pushed is None else pushed  # a push: the NACK said it has newest
                        self._send_item(items[again - first], again, mission_type)
                    else:
                        open_transfer()
                    deadline = self._reply_deadline()
                    continue
                if msg.get_type() in _REQUESTS:
                    seq = msg.seq
                    if seq < first or seq > last:
                        if newest < first and first <= last:
                            continue  # a request left over from another transfer
                        raise fail(f"the vehicle asked for item {seq - seq_offset}, outside "
                                   f"{first - seq_offset}..{last - seq_offset}", "item", seq)
                    if seq > newest + 1 and not (pushed is not None and seq == pushed + 1):
                        continue  # cannot skip ahead: stale or out of order
                    if seq > newest:
                        newest = seq
                        pushed = None
                        pending_nack = None
                        retries = 0
                        exchange.answered()  # a round trip, unless we sent that step twice
                        deadline = self._reply_deadline()
                        if progress is not None:
                            progress(seq - first, len(items))
                    elif seq == newest:
                        pending_nack = None  # asked again after a NACK: the transfer goes on
                    # An older seq is a late duplicate; answering it costs one frame.
                    if seq == newest:
                        exchange.sent()  # a second send of the step voids its sample (Karn)
                    self._send_item(items[seq - first], seq, mission_type)
                    continue
                # MISSION_ACK
                if msg.type == ACCEPTED:
                    if first > last or last in (newest, pushed):
                        exchange.answered()
                        if progress is not None:
                            progress(len(items), len(items))
                        return
                    continue  # stale: not every item was sent yet
                if newest < first and msg.type == mavlink.MAV_MISSION_ERROR:
                    # Busy: a transfer of ours may still be open on the vehicle (a download
                    # whose closing ACK was lost, an upload we gave up on): PX4 refuses a
                    # MISSION_COUNT until its own timeout. Close it; the next timeout asks again.
                    self.cancel(mission_type)
                    pending_nack = msg.type
                    continue
                if newest < first and msg.type == mavlink.MAV_MISSION_DENIED:
                    # ArduPilot is receiving a list: ours, whose first request was lost (it
                    # asks again within a second of its clock, while our faster resend of the
                    # opener is DENIED), or another station's, which it drops after 8 s of its
                    # clock. Either way wait for it, up to BUSY_HOLD_S of its time.
                    if busy is None:
                        busy = Deadline(BUSY_HOLD_S, self.link.clock, BUSY_HOLD_WALL_FLOOR_S)
                    if not busy.expired():
                        pending_nack = msg.type
                        continue
                if copies_denied and newest >= first and msg.type == mavlink.MAV_MISSION_DENIED:
                    continue  # the answer to a late copy of our opener; our transfer goes on
                if msg.type == INVALID_SEQUENCE and first <= newest < last and pushed is None:
                    # A copy of item `newest` came after the vehicle took it (its request for
                    # the next was lost): ArduPilot takes the item it expects unasked, so send
                    # it now rather than wait out the vehicle's re-request (a second of its clock).
                    pushed = newest + 1
                    exchange.sent()
                    self._send_item(items[pushed - first], pushed, mission_type)
                    deadline = self._reply_deadline()
                    pending_nack = msg.type
                    continue
                if newest < first or msg.type in FINAL_NACKS:
                    stage = "count" if newest < first else "item"
                    where = "" if newest < first else f" at item {newest - seq_offset}"
                    raise fail(f"the vehicle answered {result_name(msg.type)}{where}", stage,
                               newest if newest >= first else None, msg.type, retries)
                pending_nack = msg.type

    def _timeout_error(self, fail, waiting_for: str, newest: int, seq_offset: int, retries: int,
                       pending_nack: int | None) -> MissionTransferFailed:
        note = self.loss_note()
        if waiting_for == "count":
            return fail(f"no request for the first item after {retries + 1} MISSION_COUNT sends"
                        f"{note}", "count", retries=retries)
        answered = ("" if pending_nack is None else
                    f", the vehicle answered a resend or a stray duplicate with "
                    f"{result_name(pending_nack)}")
        if waiting_for == "ack":
            return fail(f"no MISSION_ACK after the last item (sent {retries + 1} times{note}"
                        f"{answered}); whether the vehicle took the mission is unknown", "ack",
                        newest, retries=retries)
        return fail(f"no request for item {newest + 1 - seq_offset} after item "
                    f"{newest - seq_offset} was sent {retries + 1} times{note}{answered}", "item", newest,
                    retries=retries)

    # ---- download ---------------------------------------------------------------------

    def request_count(self, mission_type: int, operation: str = "count") -> int:
        """How many items the vehicle has (MISSION_REQUEST_LIST, then an ACK to end it)."""
        sysid, compid = self._target()
        with self._subscribe(("MISSION_COUNT", "MISSION_ACK"), mission_type) as sub:
            count = self._request_list(sub, sysid, compid, mission_type, operation)
        self._send_ack(mission_type)
        return count

    def _exchange(self, sub, send: Callable[[], None], answer: Callable[[object, int], object],
                  operation: str, stage: str, seq: int | None = None, *, is_reply: bool = True):
        """Send, wait for `answer(msg, attempt)` to return non-None; resend on timeout.

        Returns (that value, resends), or (None, resends) once the budget brought nothing.
        `answer` may raise to end the exchange (a NACK). The answer times the link's round
        trip when it is a reply to the send (`is_reply`), not a message streamed anyway.
        """
        attempt = 0
        exchange = Exchange(self.timer)
        while True:
            exchange.sent()
            send()
            deadline = self._reply_deadline()
            while not deadline.expired():
                msg = sub.get(deadline.wall_remaining())
                if msg is not None:
                    value = answer(msg, attempt)
                    if value is not None:
                        if is_reply:
                            exchange.answered()
                        return value, attempt
            self._timed_out(deadline)
            self._check_vehicle(operation, stage, seq, attempt)
            if attempt >= self.budget():
                return None, attempt
            attempt += 1
            self.resends += 1

    def _request_list(self, sub, sysid: int, compid: int, mission_type: int, operation: str) -> int:
        def send() -> None:
            self.link.send(self.link.mav.mission_request_list_encode(sysid, compid, mission_type))

        def answer(msg, attempt: int) -> int | None:
            if msg.get_type() == "MISSION_COUNT":
                return int(msg.count)
            if msg.get_type() == "MISSION_ACK" and msg.type not in (ACCEPTED, *AMBIGUOUS_NACKS):
                raise MissionTransferFailed(operation, f"the vehicle answered "
                                            f"{result_name(msg.type)} to the list request",
                                            stage="list", result=result_name(msg.type),
                                            retries=attempt)
            return None

        count, resends = self._exchange(sub, send, answer, operation, "list")
        if count is None:
            raise MissionTransferFailed(operation, f"no MISSION_COUNT after "
                                        f"{resends + 1} MISSION_REQUEST_LIST sends{self.loss_note()}",
                                        stage="list", retries=resends)
        return count

    def download(self, mission_type: int, *, seq_offset: int = 0,
                 progress: Progress | None = None) -> list[MissionItem]:
        """The vehicle's whole list of `mission_type`, in wire numbering.

        A vehicle may abandon a download half-way (PX4 NACKs a request that is neither the
        next item nor the last one again, which a late duplicate on the link can be; the
        NACK itself may be lost): if it NACKs or stops answering while its heartbeat goes
        on, the download starts again from a fresh MISSION_REQUEST_LIST, at most
        `DOWNLOAD_RESTARTS` times.
        """
        for restart in range(DOWNLOAD_RESTARTS + 1):
            try:
                return self._download_once(mission_type, seq_offset, progress)
            except MissionTransferFailed as failure:
                if (failure.stage != "item" or restart == DOWNLOAD_RESTARTS
                        or not self.link.vehicle_connected):
                    if restart:
                        failure.args = (f"{failure.args[0]} (after {restart} restarts)",)
                    raise
                log.info("%s: restarting the download", failure)
                self.restarts += 1
        raise AssertionError("unreachable")

    def _download_once(self, mission_type: int, seq_offset: int,
                       progress: Progress | None) -> list[MissionItem]:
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

    def read_items(self, mission_type: int, seqs: Sequence[int], *,
                   seq_offset: int = 0) -> tuple[int, list[MissionItem]]:
        """The list's count and its items at wire `seqs` (those below the count), without
        reading the rest: for a vehicle that answers item requests in any order (ArduPilot;
        PX4 answers only in order from 0, so use `download` there)."""
        sysid, compid = self._target()
        operation = f"read-back of {type_name(mission_type)} items"
        types = ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK")
        with self._subscribe(types, mission_type) as sub:
            count = self._request_list(sub, sysid, compid, mission_type, operation)
            items = [self._fetch(sub, sysid, compid, seq, count, mission_type, operation, seq_offset)
                     for seq in seqs if seq < count]
        self._send_ack(mission_type)
        return count, items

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

        item, resends = self._exchange(sub, send, answer, operation, "item", seq - seq_offset)
        if item is None:
            raise MissionTransferFailed(operation, f"no item {seq - seq_offset} after "
                                        f"{resends + 1} requests{self.loss_note()}", stage="item",
                                        seq=seq - seq_offset, retries=resends)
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
            done, resends = self._exchange(sub, send, answer, operation, "clear")
            if done is None:
                raise MissionTransferFailed(operation, f"no MISSION_ACK after "
                                            f"{resends + 1} MISSION_CLEAR_ALL sends{self.loss_note()}",
                                            stage="clear", retries=resends)

    def set_current_message(self, wire_seq: int, *, seq_offset: int = 0) -> None:
        """MISSION_SET_CURRENT, retried until MISSION_CURRENT reports `wire_seq`."""
        sysid, compid = self._target()
        link = self.link

        def send() -> None:
            link.send(link.mav.mission_set_current_encode(sysid, compid, wire_seq))

        operation = "set current item"
        with link.subscribe(("MISSION_CURRENT",), link.from_vehicle) as sub:
            done, resends = self._exchange(sub, send, lambda msg, _a: True if msg.seq == wire_seq
                                           else None, operation, "set-current", wire_seq - seq_offset,
                                           is_reply=False)  # MISSION_CURRENT is streamed too
            if done:
                return
        raise MissionTransferFailed(operation, f"the vehicle did not report item "
                                    f"{wire_seq - seq_offset} as current after "
                                    f"{resends + 1} MISSION_SET_CURRENT sends{self.loss_note()}",
                                    stage="set-current", seq=wire_seq - seq_offset,
                                    retries=resends)
