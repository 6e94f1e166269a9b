"""The loop's own mission writes against a third-party vehicle: MAVSDK's MissionRawServer.

A MissionRawServer is only the vehicle's side of the mission protocol (no position, no
flight), so the loop cannot fly it; what it must show is that every list the loop writes in
flight (the first one, then one short list per decision: a generic vehicle starts again at
the upload's current item) arrives exactly as sent, `current` flag included, and reads back
unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from mavsdk.plugins.mission_raw_server import MissionRawServerResult

from sitl_mock import free_udp_port
from sitl_mock.mavsdk_autopilot import MavsdkAutopilot, as_tuple
from uavmon.fly.items import FlightItems
from uavmon.fly.path import FlightClock
from uavmon.fly.rolling import LONG_HOLD_S, RollingMission
from uavmon.geo.network import NetworkArea
from uavmon.mavlink import Vehicle
from uavmon.mavlink.mission_transfers import list_difference
from uavmon.model.grid import Grid
from uavmon.planners.tour import closed_tour

pytestmark = pytest.mark.timeout(60)


def test_every_list_the_loop_writes_is_received_exactly_and_reads_back_unchanged():
    port = free_udp_port()
    autopilot = MavsdkAutopilot(port)
    grid = Grid(4, 4, 100_000.0, 100_000.0)
    area = NetworkArea.at(grid, 0.2930, 36.8990)
    items = FlightItems(area, alt_m=100.0, accept_radius_m=2.0)
    try:
        with Vehicle.connect(f"udpin:127.0.0.1:{port}", timeout_s=10) as vehicle:
            assert not vehicle.keeps_current_item_on_upload  # generic: it restarts at `current`
            rolling = RollingMission(vehicle, FlightClock(vehicle.link), items.speed(19.23), 649)
            first = [items.takeoff(*area.home_latlon()), items.speed(19.23), items.waypoint(0, LONG_HOLD_S)]
            rolling.begin(first, current_index=2)
            sent = [[replace(item, seq=i) for i, item in enumerate(first)]]
            tour = closed_tour(grid, 0)
            for k, cell in enumerate(tour[1:6], start=1):
                written = rolling.advance(items.waypoint(cell, LONG_HOLD_S), hold_end_boot_ms=0.0)
                assert written.index == 2 and rolling.on_board[2].x == items.waypoint(cell, 0).x
                sent.append([replace(item, seq=i, current=1 if i == 1 else 0)
                             for i, item in enumerate(rolling.on_board)])
                back = vehicle.download_mission().items
                assert list_difference(rolling.on_board, back, vehicle.flavour) is None, k
            received = autopilot.incoming(len(sent))
    finally:
        autopilot.close()
    assert [result for result, _ in received] == [MissionRawServerResult.SUCCESS] * len(sent)
    for k, ((_, got), wire) in enumerate(zip(received, sent, strict=True)):
        assert [as_tuple(i) for i in got] == [as_tuple(i) for i in wire], f"upload {k}"
    assert rolling.writes == len(sent) and rolling.resends == 0
