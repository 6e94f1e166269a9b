"""The mission protocol as ArduPilot answers it (`GCS_MAVLink/MissionItemProtocol.cpp`).

One upload at a time per list; a second ground station gets DENIED; items are asked for with
the legacy MISSION_REQUEST; an out-of-order item gets an INVALID_SEQUENCE NACK and the
transfer goes on; re-requests every second; a transfer silent for 8 s ends with
OPERATION_CANCELLED and "Mission upload timeout"; the uploaded seq 0 is ignored (home stays
there); MISSION_WRITE_PARTIAL_LIST replaces or appends a range. A download needs no state:
each request is answered as it comes, unless an upload of the same list runs.
"""

from __future__ import annotations

from sitl_mock.mission_protocol import SEV_WARNING, Upload, VehicleMissionProtocol
from sitl_mock.readiness import mission_storage_limit
from sitl_mock.transport import Peer
from uavmon.mavlink.codec import (
    DENIED,
    ERROR,
    INVALID_SEQUENCE,
    NO_SPACE,
    OPERATION_CANCELLED,
    UNSUPPORTED,
)
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

NO_NAV_COMMAND = 0xFFFF  # AP_Mission's "no current nav command" index


class ArduPilotVehicleMissionProtocol(VehicleMissionProtocol):
    """ArduPilot's answers: NACK and go on, partial writes, home at seq 0."""

    unknown_list_result = UNSUPPORTED
    lists_need_mavlink2 = True
    plan_received_text = "Flight plan received"
    count_before_beyond_error = True
    can_truncate_upload = True

    def _count(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> None:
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

    def _item_fits(self, peer: Peer, msg: mavlink.MAVLink_message, up: Upload, mission_type: int) -> bool:
        if mission_type != up.mission_type:
            return False  # another list's protocol is idle (ArduPilot: no link, no answer)
        if msg.seq != up.expected:
            self._ack_to(peer, msg, INVALID_SEQUENCE, mission_type)
            return False
        if not self._same_partner(msg):
            self._ack_to(peer, msg, DENIED, mission_type)
            return False
        return True

    def _on_partial(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        if not self._for_us(msg):
            return
        mission_type = getattr(msg, "mission_type", 0)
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

    def _uploading(self, mission_type: int) -> bool:
        return self.upload is not None and self.upload.mission_type == mission_type

    def _may_list(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int,
                  items: list[MissionItem]) -> bool:
        if self._uploading(mission_type):
            self._ack_to(peer, msg, DENIED, mission_type)
            return False
        return True

    def _may_send_item(self, peer: Peer, msg: mavlink.MAVLink_message, mission_type: int) -> bool:
        return self._may_list(peer, msg, mission_type, [])

    def _current_flag(self, item: MissionItem, executing: int | None) -> int:
        # ArduPilot compares the item's *command id* with the current nav index
        # (MissionItemProtocol_Waypoints::get_item); a ground station sees exactly that.
        return 1 if item.command == (executing if executing is not None else NO_NAV_COMMAND) else 0

    def _clear_refused(self, peer: Peer, msg: mavlink.MAVLink_message, kinds: list[int]) -> bool:
        assert self.upload is not None
        if self.upload.mission_type not in kinds:
            return False
        self._ack_to(peer, msg, ERROR, getattr(msg, "mission_type", 0))
        return True

    def _timed_out(self, up: Upload) -> None:
        self._ack(up.peer, up.sysid, up.compid, OPERATION_CANCELLED, up.mission_type)
        self.host.statustext("Mission upload timeout", SEV_WARNING)
