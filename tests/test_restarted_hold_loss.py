"""Restarted holds through a lossy link (issue 12): what a lost frame of the loop's partial
write costs, against the real ArduPilot mock over UDP on 127.0.0.1.

A relay between uavmon and the mock drops chosen frames (not random ones), so each test
meets exactly the loss it is about.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from collections import Counter
from collections.abc import Callable

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink_dialect

from sitl_mock import MockVehicle
from sitl_mock.raw_gcs import waypoints
from uavmon.mavlink import Vehicle

pytestmark = pytest.mark.timeout(60)
REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")


class DroppingRelay:
    """UDP relay ground station <-> vehicle that drops the vehicle's frames `drop` picks
    (each datagram is parsed; the mock sends one frame per datagram) and counts the item
    requests the vehicle sent, by seq."""

    def __init__(self, vehicle_port: int) -> None:
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.drop: Callable[[object], bool] = lambda msg: False
        self.requests: Counter[int] = Counter()
        self._gcs: tuple[str, int] | None = None
        self._down = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # ground station side
        self._down.bind(("127.0.0.1", 0))
        self._up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # vehicle side
        self._up.bind(("127.0.0.1", 0))
        self._parser = mavlink_dialect.MAVLink(None)
        self._parser.robust_parsing = True
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._uplink, daemon=True),
                         threading.Thread(target=self._downlink, daemon=True)]
        for thread in self._threads:
            thread.start()

    @property
    def port(self) -> int:
        return self._down.getsockname()[1]

    def _uplink(self) -> None:
        self._down.settimeout(0.05)
        while not self._stop.is_set():
            with contextlib.suppress(TimeoutError):
                data, self._gcs = self._down.recvfrom(65535)
                self._up.sendto(data, self.vehicle)

    def _downlink(self) -> None:
        self._up.settimeout(0.05)
        while not self._stop.is_set():
            with contextlib.suppress(TimeoutError):
                data, _ = self._up.recvfrom(65535)
                messages = self._parser.parse_buffer(data) or []
                if any(m.get_type() in REQUESTS for m in messages):
                    for m in messages:
                        self.requests[m.seq] += 1
                if self._gcs is not None and not any(self.drop(m) for m in messages):
                    self._down.sendto(data, self._gcs)

    def close(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(2)
        self._down.close()
        self._up.close()


@contextlib.contextmanager
def ardupilot_through_relay():
    # Real time: the mock asks again for an item after a second of its clock, as ArduPilot.
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=1.0) as mock:
        relay = DroppingRelay(mock.port())
        try:
            with Vehicle.connect(f"udpout:127.0.0.1:{relay.port}", timeout_s=10) as vehicle:
                yield mock, relay, vehicle
        finally:
            relay.close()


def test_a_lost_request_for_the_next_item_costs_one_resend_not_the_vehicles_rerequest():
    """The loop's write [the held waypoint, the next one]: the vehicle takes the first and its
    request for the second is lost. Our resend of the first is NACKed INVALID_SEQUENCE (the
    vehicle has it); the second item then goes unasked, and the write completes without the
    vehicle having to ask again (a second of its clock: 200 s of flight at 200x)."""
    with ardupilot_through_relay() as (mock, relay, vehicle):
        items = waypoints(mock.home, 3, alt=30.0)
        vehicle.upload_mission(items)
        relay.requests.clear()
        new_wire_seq = 1 + len(items)  # home at seq 0
        dropped = []

        def drop_first_request_for_new(msg) -> bool:
            if msg.get_type() in REQUESTS and msg.seq == new_wire_seq and not dropped:
                dropped.append(msg)
                return True
            return False

        relay.drop = drop_first_request_for_new
        held = waypoints(mock.home, 3, alt=31.0)[-1]
        new = waypoints(mock.home, 4, alt=30.0)[-1]
        on_board = vehicle.append_mission([new], replace_last=held)
        assert dropped, "the relay never saw the request it was to drop"
        assert relay.requests[new_wire_seq] == 1, relay.requests  # the vehicle never asked again
        assert [i.z for i in mock.mission_items()[1:]] == [30.0, 30.0, 31.0, 30.0]
        assert len(on_board) == 4 and vehicle.protocol.resends == 1
