"""A small vehicle side of the mission protocol over real UDP, with faults a test injects.

It exists to put the ground station through the awkward cases deterministically: the
legacy MISSION_REQUEST, a NACK followed by a re-request (ArduPilot's NACK-then-continue),
duplicate requests, a lost final ACK, a refused item that ends the transfer, and
ArduPilot's habit of writing items in place as they arrive (PX4 stages them). Everything
goes over a pymavlink connection on 127.0.0.1, as a real autopilot's would.

`faults(event, seq)` is called at each step and returns None (behave) or an action:
  event "item" (an item arrived): "drop" (as if lost), "refuse" (NACK UNSUPPORTED_FRAME and
  end the transfer), "nack_then_rerequest" (NACK ERROR, then ask for it again);
  event "request" (about to ask for seq): "duplicate" (ask twice);
  event "ack" (all items in): "lose" (send no ACK).

`command_replies(msg)` decides the answers to a COMMAND_LONG: a list of MAV_RESULTs sent
0.05 s apart (empty: as if the command was lost), plus optional STATUSTEXT in `say`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from uavmon.mavlink.codec import item_from_message
from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.items import MissionItem

Faults = Callable[[str, int], str | None]


class ScriptedVehicle:
    def __init__(self, gcs_port: int, *, autopilot: int = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                 mission: list[MissionItem] | None = None, faults: Faults | None = None,
                 command_replies: Callable[[object], list[int]] | None = None) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=1,
                                               source_component=1)
        self.autopilot = autopilot
        self.in_place = autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        self.mission: list[MissionItem] = list(mission or [])
        self.faults = faults or (lambda _event, _seq: None)
        self.completed_uploads = 0
        self.command_replies = command_replies or (lambda _msg: [mavlink.MAV_RESULT_ACCEPTED])
        self.commands_seen: list[tuple[int, int]] = []  # (command, confirmation)
        self.say: str | None = None
        self.received_items: list[tuple[int, str]] = []  # (seq, message type) as they came
        self._rx: dict | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._start = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    # ---- plumbing ---------------------------------------------------------------------

    def _send(self, msg) -> None:
        with self._lock:
            self.conn.mav.send(msg)

    def _boot_ms(self) -> int:
        return int((time.monotonic() - self._start) * 1000)

    def _run(self) -> None:
        next_beat = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_beat:
                self._send(self.conn.mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR,
                                                          self.autopilot, 0, 0, 3))
                self._send(self.conn.mav.system_time_encode(int(time.time() * 1e6),
                                                            self._boot_ms()))
                next_beat = now + 0.1
            with self._lock:
                msg = self.conn.recv_msg()
            if msg is None:
                self.conn.select(0.02)
                continue
            handler = getattr(self, f"_on_{msg.get_type().lower()}", None)
            if handler is not None:
                handler(msg)

    def _ack(self, result: int, mission_type: int = 0) -> None:
        self._send(self.conn.mav.mission_ack_encode(255, 190, result, mission_type))

    def _request(self, seq: int) -> None:
        times = 2 if self.faults("request", seq) == "duplicate" else 1
        for _ in range(times):
            if self.in_place:  # ArduPilot asks with the legacy message
                self._send(self.conn.mav.mission_request_encode(255, 190, seq, 0))
            else:
                self._send(self.conn.mav.mission_request_int_encode(255, 190, seq, 0))

    # ---- upload -----------------------------------------------------------------------

    def _on_mission_count(self, msg) -> None:
        self._rx = {"count": msg.count, "next": 0, "staged": []}
        if self.in_place:
            del self.mission[msg.count:]  # ArduPilot truncates at once
        if msg.count == 0:
            self._finish()
            return
        self._request(0)

    def _on_mission_item_int(self, msg) -> None:
        self.received_items.append((msg.seq, msg.get_type()))
        rx = self._rx
        if rx is None:
            self._ack(mavlink.MAV_MISSION_ERROR)  # not receiving (as ArduPilot answers)
            return
        if msg.seq != rx["next"]:
            self._ack(mavlink.MAV_MISSION_INVALID_SEQUENCE)  # and carry on
            return
        action = self.faults("item", msg.seq)
        if action == "drop":
            return
        if action == "refuse":
            self._ack(mavlink.MAV_MISSION_UNSUPPORTED_FRAME)
            self._rx = None
            return
        if action == "nack_then_rerequest":
            self._ack(mavlink.MAV_MISSION_ERROR)
            self._request(msg.seq)
            return
        item = item_from_message(msg)
        if self.in_place:
            if msg.seq < len(self.mission):
                self.mission[msg.seq] = item
            else:
                self.mission.append(item)
        else:
            rx["staged"].append(item)
        rx["next"] += 1
        if rx["next"] == rx["count"]:
            self._finish()
        else:
            self._request(rx["next"])

    def _finish(self) -> None:
        rx, self._rx = self._rx, None
        if not self.in_place:
            self.mission = rx["staged"]
        self.completed_uploads += 1
        if self.faults("ack", rx["count"]) != "lose":
            self._ack(mavlink.MAV_MISSION_ACCEPTED)

    # ---- commands -------------------------------------------------------------------

    def _on_command_long(self, msg) -> None:
        self.commands_seen.append((msg.command, msg.confirmation))
        replies = self.command_replies(msg)
        if replies and self.say:
            self._send(self.conn.mav.statustext_encode(mavlink.MAV_SEVERITY_CRITICAL,
                                                       self.say.encode()))
        for i, result in enumerate(replies):
            if i:
                time.sleep(0.05)
            self._send(self.conn.mav.command_ack_encode(msg.command, result, 0, 0, 255, 190))

    # ---- download and clear -----------------------------------------------------------

    def _on_mission_request_list(self, msg) -> None:
        self._send(self.conn.mav.mission_count_encode(255, 190, len(self.mission), msg.mission_type))

    def _on_mission_request_int(self, msg) -> None:
        if msg.seq >= len(self.mission):
            self._ack(mavlink.MAV_MISSION_ERROR)
            return
        it = self.mission[msg.seq]
        self._send(self.conn.mav.mission_item_int_encode(
            255, 190, msg.seq, it.frame, it.command, it.current, it.autocontinue, it.param1,
            it.param2, it.param3, it.param4, it.x, it.y, it.z, msg.mission_type))

    def _on_mission_clear_all(self, msg) -> None:
        self.mission = []
        self._ack(mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.conn.close()
