"""A real third-party vehicle for tests: MAVSDK (v4 native binding) as the *autopilot* side.

MAVSDK's MissionRawServer implements the vehicle side of the MAVLink mission protocol;
it reports every upload it accepts through `subscribe_incoming_mission`. The autopilot
sends its heartbeats and answers to `udpout://127.0.0.1:PORT`, where our ground station
listens (`udpin:127.0.0.1:PORT`).
"""

from __future__ import annotations

import math
import threading

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw_server import MissionRawServer


class MavsdkAutopilot:
    """A MAVSDK autopilot that sends to the ground station at 127.0.0.1:`gcs_port`."""

    def __init__(self, gcs_port: int) -> None:
        self.gcs_port = gcs_port
        self._lock = threading.Condition()  # notified by the server's callbacks
        self._incoming: list[tuple[object, list]] = []
        self.clears = 0
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
        self.mavsdk.add_any_connection(f"udpout://127.0.0.1:{gcs_port}")
        self.server = MissionRawServer(self.mavsdk.server_component(0))
        self.server.subscribe_incoming_mission(self._on_mission)
        self.server.subscribe_clear_all(self._on_clear)

    def _on_mission(self, result, plan, _user_data) -> None:
        with self._lock:
            self._incoming.append((result, list(plan.mission_items)))
            self._lock.notify_all()

    def _on_clear(self, _data, _user_data) -> None:
        with self._lock:
            self.clears += 1
            self._lock.notify_all()

    def incoming(self, count: int = 1, timeout_s: float = 5.0) -> list[tuple[object, list]]:
        """The first `count` missions the server reported (waits for them)."""
        with self._lock:
            self._lock.wait_for(lambda: len(self._incoming) >= count, timeout_s)
            return list(self._incoming)

    def wait_clears(self, count: int, timeout_s: float = 5.0) -> int:
        """How many MISSION_CLEAR_ALL the server reported, once `count` came (or timeout)."""
        with self._lock:
            self._lock.wait_for(lambda: self.clears >= count, timeout_s)
            return self.clears

    def reset(self) -> None:
        with self._lock:
            self._incoming.clear()
            self.clears = 0

    def close(self) -> None:
        self.mavsdk.destroy()


def as_tuple(item) -> tuple:
    """The wire fields of a MAVSDK MissionItem or a uavmon MissionItem, comparable (NaN = NaN)."""
    fields = (item.seq, item.frame, item.command, item.current, item.autocontinue, item.param1,
              item.param2, item.param3, item.param4, item.x, item.y, item.z, int(item.mission_type))
    return tuple("NaN" if isinstance(v, float) and math.isnan(v) else v for v in fields)
