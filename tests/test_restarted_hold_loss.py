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

from sitl_mock import MockVehicle, Timing
from sitl_mock.raw_gcs import waypoints
from uavmon.fly.loop import FlightLoop, FlyOptions
from uavmon.fly.replay_heads import HeadsRadio, ReplayHeads
from uavmon.geo.network import NetworkArea
from uavmon.mavlink import Vehicle
from uavmon.planners import make_planner
from uavmon.sim.batch import run_seed
from uavmon.sim.engine import fly as fly_offline
from uavmon.sim.scenario_options import ScenarioOptions, build_scenario

pytestmark = pytest.mark.timeout(60)
REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")


class DroppingRelay:
    """UDP relay ground station <-> vehicle that drops the vehicle's frames `drop` picks
    (each datagram is parsed; the mock sends one frame per datagram), shows `watch` what the
    ground station sends, and counts the item requests the vehicle sent, by seq."""

    def __init__(self, vehicle_port: int) -> None:
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.drop: Callable[[object], bool] = lambda msg: False
        self.watch: Callable[[object], None] = lambda msg: None
        self.requests: Counter[int] = Counter()
        self._gcs: tuple[str, int] | None = None
        self._down = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # ground station side
        self._down.bind(("127.0.0.1", 0))
        self._up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # vehicle side
        self._up.bind(("127.0.0.1", 0))
        self._parser = mavlink_dialect.MAVLink(None)
        self._parser.robust_parsing = True
        self._up_parser = mavlink_dialect.MAVLink(None)
        self._up_parser.robust_parsing = True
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
                for msg in self._up_parser.parse_buffer(data) or []:
                    self.watch(msg)
                self._up.sendto(data, self.vehicle)

    def _downlink(self) -> None:
        self._up.settimeout(0.05)
        while not self._stop.is_set():
            with contextlib.suppress(TimeoutError):
                data, _ = self._up.recvfrom(65535)
                messages = self._parser.parse_buffer(data) or []
                self.requests.update(m.seq for m in messages if m.get_type() in REQUESTS)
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


class LateRewrites:
    """For every write [held waypoint, next waypoint] the loop makes: lose the vehicle's first
    request for the next waypoint, and the INVALID_SEQUENCE answers to our resends of the held
    one, so the next waypoint goes only when the vehicle asks again (its re-request timer):
    each such write lands about REREQUEST_WALL_S late, with nothing else lost."""

    def __init__(self, relay: DroppingRelay) -> None:
        self.next_seq: int | None = None  # the write in progress, until the vehicle asks again
        self.asked = 0
        self.writes = 0
        relay.watch, relay.drop = self.watch, self.drop

    def watch(self, msg) -> None:
        if msg.get_type() == "MISSION_WRITE_PARTIAL_LIST" and msg.end_index == msg.start_index + 1 \
                and msg.end_index != self.next_seq:
            self.next_seq, self.asked = msg.end_index, 0
            self.writes += 1

    def drop(self, msg) -> bool:
        if self.next_seq is None:
            return False
        if msg.get_type() in REQUESTS and msg.seq == self.next_seq:
            self.asked += 1
            if self.asked > 1:
                self.next_seq = None
            return self.asked == 1
        return msg.get_type() == "MISSION_ACK" and msg.type == mavlink_dialect.MAV_MISSION_INVALID_SEQUENCE


SPEEDUP = 100.0
MARGIN_S = 40.0  # 400 ms of wall time at 100x: ample on a loaded machine
REREQUEST_WALL_S = 0.3  # the mock asks again after this: 30 s of flight at 100x


def test_restarted_holds_of_late_writes_end_by_the_beat_and_the_flight_is_the_offline_one():
    """The closed loop on the ArduPilot mock, which starts the held waypoint's hold again on
    every write (as ArduCopter does), with every write [the held waypoint with the rest of its
    hold, the next one] landing some 30 s of flight late. Each restarted hold then ends up to
    30 s after its beat (V + h, h = 40 s): the next cell is still reached in time, but only
    if the next hold is again cut to end on its beat, not 30 s after it, else the lateness
    adds up from visit to visit until visits come late and the flight leaves the offline run.
    So every visit must be the offline engine's, none late."""
    scenario = build_scenario(ScenarioOptions(dataset="zebra:animals=60", hours=0.25, area_w_km=6.0,
                                              area_h_km=6.0, rows=3, cols=3))
    area = NetworkArea.at(scenario.grid, 0.2930, 36.8990)
    lat, lon = area.home_latlon()
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=SPEEDUP,
                     home=(lat, lon, 1800.0), timing=Timing(rerequest_floor_s=REREQUEST_WALL_S)) as mock:
        heads_link = mock.add_link("udpin:127.0.0.1:0", max_stream_hz=200.0)
        heads = ReplayHeads.for_scenario(scenario, area.frame)
        radio = HeadsRadio(heads, f"udpout:127.0.0.1:{heads_link.rsplit(':', 1)[1]}", 8 / MARGIN_S)
        relay = DroppingRelay(mock.port())
        late = LateRewrites(relay)
        try:
            with Vehicle.connect(f"udpout:127.0.0.1:{relay.port}") as vehicle:
                loop = FlightLoop(vehicle, scenario, area, make_planner("mdp", scenario.params),
                                  run_seed(0, 0), heads, FlyOptions(margin_s=MARGIN_S, speedup_hint=SPEEDUP))
                record = loop.fly()
        finally:
            radio.close()
            relay.close()
    offline = fly_offline(scenario, make_planner("mdp", scenario.params), run_seed(0, 0))
    assert record.complete and late.writes >= 4, (record.complete, late.writes)
    assert record.late_arrivals == 0, (record.late_arrivals, record.idle_s)
    assert [(v.cell, v.arrival_s) for v in record.visits] == [(v.cell, v.arrival_s) for v in offline.visits]
    for online, reference in zip(record.visits, offline.visits, strict=True):
        assert online.event_times_s.tolist() == reference.event_times_s.tolist()
