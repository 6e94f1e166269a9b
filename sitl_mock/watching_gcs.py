"""A second ground station that watches a vehicle another one flies: tests and benchmarks.

pymavlink calling itself system 255, component 190, as QGroundControl does and as uavmon does:
only the link tells the two apart, so the vehicle must answer each on its own link. It keeps
every message it hears, in order, and resends its requests until they are answered.
"""

from __future__ import annotations

import threading
from collections import Counter
from collections.abc import Callable

from pymavlink import mavutil

from uavmon.mavlink.wire import mavlink

SAFETY_S = 60.0  # a generous bound for what should take a fraction of it (never a measurement)
RESEND_S = 1.0  # a request unanswered this long is sent again (a resend, not an assertion)
ARDUCOPTER_AUTO = 3
ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED


class Watcher:
    """A second ground station: heartbeats, every message it hears kept in order, requests with
    resends. Replies are expected on its own link only."""

    def __init__(self, device: str, source_system: int = 255, **options: object) -> None:
        self.device = device
        self.conn = mavutil.mavlink_connection(device, source_system=source_system, source_component=190,
                                               **options)
        self.heard: list = []
        self.denied = 0
        self._cond = threading.Condition()
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._read, daemon=True),
                         threading.Thread(target=self._beat, daemon=True)]
        for thread in self._threads:
            thread.start()

    @property
    def port(self) -> int:
        """Where it listens (udpin, tcpin)."""
        return getattr(self.conn, "listen", self.conn.port).getsockname()[1]

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self.conn.recv_match(blocking=True, timeout=0.2)
            except OSError:
                continue
            if msg is not None and msg.get_type() != "BAD_DATA":
                with self._cond:
                    self.heard.append(msg)
                    self._cond.notify_all()

    def _beat(self) -> None:
        while not self._stop.wait(0.5):
            self.send(self.conn.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                     0, 0, 0))

    def send(self, msg) -> None:
        with self._send_lock:
            self.conn.mav.send(msg)

    def mark(self) -> int:
        with self._cond:
            return len(self.heard)

    def wait(self, match: Callable[[object], bool], since: int = 0, timeout: float = RESEND_S):
        """The first message from the vehicle from `since` on that matches, or None."""
        def found():
            return next((m for m in self.heard[since:] if m.get_srcSystem() == 1 and match(m)), None)
        with self._cond:
            self._cond.wait_for(found, timeout)
            return found()

    def expect(self, what: str, match: Callable[[object], bool], since: int = 0):
        msg = self.wait(match, since, SAFETY_S)
        if msg is None:
            with self._cond:
                heard = Counter(m.get_type() for m in self.heard)
            raise AssertionError(f"the watcher on {self.device} never got {what}; it heard {dict(heard)}")
        return msg

    def of_type(self, name: str) -> list:
        with self._cond:
            return [m for m in self.heard if m.get_type() == name and m.get_srcSystem() == 1]

    def command(self, command: int, *params: float) -> object:
        """COMMAND_LONG to the vehicle until its COMMAND_ACK comes back (here)."""
        args = (list(params) + [0.0] * 7)[:7]
        for confirmation in range(int(SAFETY_S / RESEND_S)):
            mark = self.mark()
            self.send(self.conn.mav.command_long_encode(1, 1, command, confirmation, *args))
            ack = self.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, mark)
            if ack is not None:
                return ack
        raise AssertionError(f"no COMMAND_ACK for command {command}")

    def request_streams(self) -> None:
        """As QGroundControl and MAVProxy do on connecting: ArduPilot streams nothing until asked."""
        for _ in range(int(SAFETY_S / RESEND_S)):
            mark = self.mark()
            self.send(self.conn.mav.request_data_stream_encode(1, 1, mavlink.MAV_DATA_STREAM_ALL, 4, 1))
            if self.wait(lambda m: m.get_type() == "GLOBAL_POSITION_INT", mark) is not None:
                return
        raise AssertionError("no GLOBAL_POSITION_INT after REQUEST_DATA_STREAM")

    def download_mission(self) -> list:
        """The mission, as a GCS reads it; started again when the vehicle refuses (ArduPilot
        refuses reads while an upload, here uavmon's next leg, is in progress) or goes quiet."""
        for _ in range(200):
            items = self._try_download()
            if items is not None:
                return items
        raise AssertionError(f"no mission download completed ({self.denied} refused)")

    def _try_download(self) -> list | None:
        def reply(kind: str, seq: int | None = None):
            def match(m) -> bool:
                if m.get_type() == "MISSION_ACK":
                    return True
                return m.get_type() == kind and (seq is None or m.seq == seq)
            return match

        mark = self.mark()
        self.send(self.conn.mav.mission_request_list_encode(1, 1, 0))
        count = self.wait(reply("MISSION_COUNT"), mark)
        if count is None or self._refused(count):
            return None
        items = []
        for seq in range(count.count):
            mark = self.mark()
            self.send(self.conn.mav.mission_request_int_encode(1, 1, seq, 0))
            item = self.wait(reply("MISSION_ITEM_INT", seq), mark)
            if item is None or self._refused(item):
                return None
            items.append(item)
        self.send(self.conn.mav.mission_ack_encode(1, 1, mavlink.MAV_MISSION_ACCEPTED, 0))
        return items

    def _refused(self, msg) -> bool:
        if msg.get_type() != "MISSION_ACK":
            return False
        self.denied += 1
        return True

    def close(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(2.0)
        self.conn.close()
