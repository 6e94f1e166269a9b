"""The mission protocol as PX4 answers it (`mavlink_mission.cpp`).

MISSION_REQUEST_INT throughout, re-requested every 250 ms; an out-of-order item is dropped
silently (the re-request asks again); another ground station's MISSION_COUNT gets
MAV_MISSION_ERROR; a transfer silent for 5 s is abandoned with the STATUSTEXT "Operation
timeout" and no ACK; a duplicate last item after completion is ACKed again; no partial
writes; a download is a state per link (SENDLIST) that the ground station's ACK ends.
"""

from __future__ import annotations

from dataclasses import dataclass

from sitl_mock.clock import Timer
from sitl_mock.mission_protocol import SEV_CRITICAL, MissionHost, Upload, VehicleMissionProtocol
from sitl_mock.mission_store import MissionStore
from sitl_mock.transport import Peer
from uavmon.mavlink.codec import ACCEPTED, ERROR, INVALID, NO_SPACE, OPERATION_CANCELLED
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem


@dataclass
class Download:
    """PX4's SENDLIST state for one link."""

    peer: Peer
    sysid: int
    compid: int
    mission_type: int
    count: int
    next_seq: int = 0
    timeout: Timer | None = None


class PX4VehicleMissionProtocol(VehicleMissionProtocol):
    """PX4's answers: staged uploads, silent drops, one transfer per link."""

    unknown_list_result = INVALID
    invalid_item_text = "IGN MISSION_ITEM: Invalid item"
    abort_severity = SEV_CRITICAL
    same_list_is_no_change = True  # the same list changes nothing (checksums)

    def __init__(self, host: MissionHost, store: MissionStore, **options: float) -> None:
        super().__init__(host, store, **options)
        self.downloads: dict[int, Download] = {}  # by link index

    def _sender(self, msg: mavlink.MAVLink_message) -> tuple[int, int]:
        return msg.get_srcSystem(), msg.get_srcComponent()

    def _count(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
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

    def _item_fits(self, peer: Peer, msg: mavlink.MAVLink_message, up: Upload, mission_type: int) -> bool:
        if not self._same_partner(msg):
            self.host.statustext("REJ. MIS ITEM: partner id mismatch", SEV_CRITICAL)
            return False
        if mission_type != up.mission_type:
            self._ack(up.peer, up.sysid, up.compid, ERROR, up.mission_type)
            return False
        self._touch(up)
        return msg.seq == up.expected  # else dropped: the re-request asks again

    def _item_outside_transfer(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
        done = self.last_completed
        if done is not None and done == (*self._sender(msg), mission_type, msg.seq):
            self._ack_to(peer, msg, ACCEPTED, mission_type)  # the GCS missed our ACK
            return
        self.host.statustext("IGN MISSION_ITEM: No transfer", SEV_CRITICAL)
        self._ack_to(peer, msg, ERROR, mission_type)

    def _may_list(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int,
                  items: list[MissionItem]) -> bool:
        current = self.downloads.get(peer.link.index)
        if current is not None and current.next_seq >= current.count:
            current = None  # all sent, the ACK was lost: a new list request may proceed
        if current is not None and (current.mission_type != mission_type
                                    or (current.sysid, current.compid) != self._sender(msg)):
            self.host.statustext("Mission download request ignored, already active")
            return False
        if self.upload is not None and self.upload.peer.link is peer.link:
            self.host.statustext("Mission download request ignored, already active")
            return False
        dl = Download(peer, *self._sender(msg), mission_type=mission_type, count=len(items))
        dl.timeout = self._timer(self.flavour.transfer_timeout_s, self.timeout_floor_s)
        self.downloads[peer.link.index] = dl
        return True

    def _may_send_item(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> bool:
        dl = self.downloads.get(peer.link.index)
        if dl is None:
            return False  # PX4 silently ignores requests outside a download
        if self._sender(msg) != (dl.sysid, dl.compid):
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

    def _current_flag(self, item: MissionItem, executing: int | None) -> int:
        return 1 if executing == item.seq else 0

    def _on_ack(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        dl = self.downloads.get(peer.link.index)
        if dl is not None and self._sender(msg) == (dl.sysid, dl.compid):
            del self.downloads[peer.link.index]
            return
        if self.upload is not None and msg.type == OPERATION_CANCELLED and self._same_partner(msg):
            self.upload = None  # the GCS gave up

    def _clear_refused(self, peer: Peer, msg: mavlink.MAVLink_message, kinds: list[int]) -> bool:
        self.host.statustext("WPM: IGN CLEAR CMD: Busy", SEV_CRITICAL)
        return True

    def _timed_out(self, up: Upload) -> None:
        self.host.statustext("Operation timeout", SEV_CRITICAL)

    def update(self) -> None:
        super().update()
        for index, dl in list(self.downloads.items()):
            assert dl.timeout is not None
            if dl.timeout.expired():
                del self.downloads[index]
                if dl.next_seq < dl.count:
                    self.host.statustext("Operation timeout", SEV_CRITICAL)

    def next_wall_due(self) -> float:
        due = super().next_wall_due()
        for dl in self.downloads.values():
            if dl.timeout is not None:
                due = min(due, dl.timeout.wall_due())
        return due
