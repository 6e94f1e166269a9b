"""A bare pymavlink ground station for probing a vehicle: tests, benchmarks, debugging.

It speaks the mission protocol by hand so a caller can send exactly the frames it means to
(out of order, from a second system id, never at all) and read exactly what comes back. It is
deliberately not uavmon's ground-station layer: the mock is checked against something that
shares no code with the product it serves.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.items import MissionItem


class RawGcs:
    """One ground station at `udpout:127.0.0.1:PORT` towards a vehicle listening there."""

    def __init__(self, port: int, sysid: int = 255, compid: int = 190, key: bytes | None = None,
                 wait_booted: bool = True) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                               source_component=compid, dialect="ardupilotmega")
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=lambda *_: True)
        self.mav = self.conn.mav
        self.statustexts: list[str] = []  # every STATUSTEXT seen, whatever was waited for
        self.first_heartbeat: mavlink.MAVLink_message | None = None
        self.heartbeat()
        if wait_booted:
            self.wait_booted()

    def wait_booted(self, timeout: float = 5.0) -> mavlink.MAVLink_message | None:
        """Like a ground station discovering a vehicle: wait for its HEARTBEAT, and for one
        that says it has booted (ArduCopter refuses uploads and arming while MAV_STATE_BOOT).
        Gives up quietly after `timeout` (a vehicle that does not answer is a test's business)."""
        def booted(msg: mavlink.MAVLink_message) -> bool:
            if self.first_heartbeat is None:
                self.first_heartbeat = msg
            return msg.get_srcComponent() == 1 and msg.system_status != mavlink.MAV_STATE_BOOT
        return self.wait("HEARTBEAT", timeout, where=booted)

    def close(self) -> None:
        self.conn.close()

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(6, 8, 0, 0, 0)
        self._last_heartbeat = time.monotonic()

    def wait(self, types: str | Sequence[str], timeout: float = 3.0,
             where: Callable[[mavlink.MAVLink_message], bool] | None = None
             ) -> mavlink.MAVLink_message | None:
        deadline = time.monotonic() + timeout
        wanted = [types] if isinstance(types, str) else list(types)
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            if time.monotonic() - self._last_heartbeat >= 1.0:  # like any GCS, 1 Hz while it listens
                self.heartbeat()
            msg = self.conn.recv_match(blocking=True, timeout=min(left, 0.2))
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT":
                self.statustexts.append(msg.text)
            if msg.get_type() in wanted and (where is None or where(msg)):
                return msg

    def drain(self) -> None:
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            if msg.get_type() == "STATUSTEXT":
                self.statustexts.append(msg.text)

    def texts(self, timeout: float = 1.0) -> list[str]:
        """STATUSTEXTs seen so far plus any arriving within `timeout`; the record is emptied."""
        while self.wait("STATUSTEXT", timeout=timeout) is not None:
            timeout = 0.2
        out, self.statustexts = self.statustexts, []
        return out

    def send_item(self, item: MissionItem, target: int = 1) -> None:
        self.mav.mission_item_int_send(target, 1, item.seq, item.frame, item.command, item.current,
                                       item.autocontinue, item.param1, item.param2, item.param3,
                                       item.param4, item.x, item.y, item.z, item.mission_type)

    def upload(self, items: Sequence[MissionItem], mission_type: int = 0, timeout: float = 5.0) -> int | None:
        """Answer every request with the item asked for; the final MISSION_ACK type (None: none)."""
        self.mav.mission_count_send(1, 1, len(items), mission_type)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            left = deadline - time.monotonic()
            msg = self.wait(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], timeout=min(1.0, left))
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ACK":
                return int(msg.type)
            self.send_item(items[msg.seq])
        return None

    def download(self, mission_type: int = 0, timeout: float = 3.0) -> list[mavlink.MAVLink_message] | None:
        self.drain()
        self.mav.mission_request_list_send(1, 1, mission_type)
        count = self.wait("MISSION_COUNT", timeout)
        if count is None:
            return None
        out = []
        for seq in range(count.count):
            self.mav.mission_request_int_send(1, 1, seq, mission_type)
            item = self.wait("MISSION_ITEM_INT", timeout, where=lambda m, s=seq: m.seq == s)
            if item is None:
                return None
            out.append(item)
        self.mav.mission_ack_send(1, 1, 0, mission_type)
        return out

    def command(self, command: int, *params: float, timeout: float = 3.0) -> int | None:
        p = [*params, *([0.0] * (7 - len(params)))]
        self.mav.command_long_send(1, 1, command, 0, *p)
        ack = self.wait("COMMAND_ACK", timeout, where=lambda m: m.command == command)
        return None if ack is None else int(ack.result)


def waypoints(home: tuple[float, float, float], count: int, frame: int = 3, alt: float = 20.0,
              with_home: bool = False, takeoff: bool = True, mission_type: int = 0,
              step_deg: float = 0.0002) -> list[MissionItem]:
    """A simple mission north-east of home: takeoff (optional) then waypoints."""
    lat0, lon0 = round(home[0] * 1e7), round(home[1] * 1e7)
    items: list[MissionItem] = []
    if with_home:
        items.append(MissionItem(0, 0, 16, x=lat0, y=lon0, z=home[2], current=1, mission_type=mission_type))
    while len(items) < count:
        i = len(items)
        command = 22 if (takeoff and i == (1 if with_home else 0)) else 16
        items.append(MissionItem(i, frame, command, x=lat0 + round(step_deg * 1e7) * i,
                                 y=lon0 + round(step_deg * 5e6) * i, z=alt, mission_type=mission_type))
    return items
