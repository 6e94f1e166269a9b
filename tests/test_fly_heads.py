"""The simulated cluster heads (offers, acknowledgements, their own link to a mock vehicle) and
the round schedule the loop flies by."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from sitl_mock import MockVehicle, free_tcp_port
from uavmon.errors import BadInput
from uavmon.fly.handover import Handover, HandoverSource
from uavmon.fly.replay_heads import HeadsRadio, ReplayHeads
from uavmon.fly.schedule import plan_timing
from uavmon.geo.frame import LocalFrame
from uavmon.geo.network import NetworkArea
from uavmon.model.grid import Grid
from uavmon.sim.scenario_options import ScenarioOptions, build_scenario

pytestmark = pytest.mark.timeout(60)
ORIGIN = (0.2930, 36.8990)


def two_heads(range_m: float = 50.0) -> tuple[ReplayHeads, LocalFrame, Grid]:
    grid = Grid(1, 2, 2000.0, 1000.0)  # two 1 km cells, centres at (-500, 0) and (500, 0)
    frame = LocalFrame(*ORIGIN)
    buffers = [(np.array([0.0, 60.0, 120.0, 600.0]), np.array([10.0, 10.0, 5.0, 10.0])),
               (np.array([30.0]), np.array([10.0]))]
    return ReplayHeads(buffers, grid.centres, frame, range_m), frame, grid


def report(heads: ReplayHeads, frame: LocalFrame, east: float, north: float, boot_ms: int):
    lat, lon = frame.to_latlon(east, north)
    return heads.feed_position(boot_ms, round(float(lat) * 1e7), round(float(lon) * 1e7))


def test_a_head_offers_what_it_buffered_up_to_the_report_and_forgets_only_what_is_acknowledged():
    heads, frame, _ = two_heads()
    assert isinstance(heads, HandoverSource)
    offers: list[Handover] = []
    assert report(heads, frame, -500.0, 0.0, 5_000) is None  # not started: the world is still
    heads.start(1_000, offers.append)  # trace t = 0 at time_boot_ms 1000
    assert report(heads, frame, 0.0, 0.0, 61_000) is None  # between the heads: out of range
    offer = report(heads, frame, -520.0, 30.0, 61_000)  # 36 m from the first head, t = 60 s
    assert offer is offers[-1] and offer.cell == 0 and offer.at_s == 60.0 and offer.at_boot_ms == 61_000
    assert offer.event_times_s.tolist() == [0.0, 60.0] and offer.event_irs.tolist() == [10.0, 10.0]
    assert [t.tolist() for t in offer.up_to(30.0)] == [[0.0], [10.0]]
    # Not acknowledged: offered again, with what happened since.
    again = report(heads, frame, -500.0, 0.0, 200_000)
    assert again.event_times_s.tolist() == [0.0, 60.0, 120.0]
    heads.acknowledge(0, 60.0)
    third = report(heads, frame, -500.0, 0.0, 200_000)
    assert third.event_times_s.tolist() == [120.0] and heads.stats.acknowledged == 2
    heads.acknowledge(0, 30.0)  # an older acknowledgement changes nothing
    assert report(heads, frame, -500.0, 0.0, 200_000).event_times_s.tolist() == [120.0]
    assert heads.pending() == 3
    heads.stop()
    assert report(heads, frame, -500.0, 0.0, 300_000) is None
    heads.start(0, offers.append)  # a new flight: full buffers again
    assert report(heads, frame, 500.0, 0.0, 40_000).event_times_s.tolist() == [30.0]
    assert heads.pending() == 5


def test_range_is_horizontal_and_reaches_only_its_own_head():
    heads, frame, _ = two_heads(range_m=20.0)
    heads.start(0, lambda offer: None)
    assert report(heads, frame, 500.0, 19.0, 1000).cell == 1
    assert report(heads, frame, 500.0, 21.0, 1000) is None
    with pytest.raises(ValueError, match="range"):
        ReplayHeads([(np.zeros(0), np.zeros(0))], np.zeros((1, 2)), frame, 0.0)


@pytest.mark.slow
def test_the_heads_radio_asks_a_vehicle_for_positions_on_its_own_link_and_offers():
    """The mock sits on the ground at the first head; the radio, on a companion link with a
    denser stream cap, hears its GLOBAL_POSITION_INT and the head offers its events."""
    heads, frame, _grid = two_heads()
    lat, lon = frame.to_latlon(-500.0, 0.0)
    offers: list[Handover] = []
    got = threading.Event()

    def on_offer(offer: Handover) -> None:
        offers.append(offer)
        if offer.at_s >= 600.0:
            got.set()

    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=200.0,
                     home=(float(lat), float(lon), 1800.0)) as vehicle:
        address = vehicle.add_link("udpin:127.0.0.1:0", max_stream_hz=400.0)
        heads.start(0, on_offer)
        radio = HeadsRadio(heads, f"udpout:127.0.0.1:{address.rsplit(':', 1)[1]}", position_hz=2.0)
        try:
            assert got.wait(20.0), f"{len(offers)} offers, last at {offers[-1].at_s if offers else None}"
        finally:
            radio.close()
    assert {o.cell for o in offers} == {0}
    assert offers[-1].event_times_s.tolist() == [0.0, 60.0, 120.0, 600.0]
    spacing = np.diff([o.at_boot_ms for o in offers])
    assert np.median(spacing) == pytest.approx(500.0, abs=1.0)  # 2 Hz of vehicle time
    assert radio.vehicle_sysid == 1


def test_the_heads_radio_over_tcp_hears_a_restarted_vehicle_again(capfd):
    """A companion link over TCP (SITL's second serial port, `tcp:127.0.0.1:5762`): the
    vehicle goes away and comes back on the same port, and the heads hear it again, quietly."""
    heads, frame, _grid = two_heads()
    lat, lon = frame.to_latlon(-500.0, 0.0)
    offers: list[Handover] = []
    port = free_tcp_port()

    def vehicle() -> MockVehicle:
        mock = MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=200.0,
                           home=(float(lat), float(lon), 1800.0)).start()
        mock.add_link(f"tcpin:127.0.0.1:{port}", max_stream_hz=400.0)
        return mock

    def offers_grow(beyond: int) -> bool:
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline:
            if len(offers) > beyond:
                return True
            time.sleep(0.02)
        return False

    mock = vehicle()
    heads.start(0, offers.append)
    radio = HeadsRadio(heads, f"tcp:127.0.0.1:{port}", position_hz=2.0)
    try:
        assert offers_grow(0)
        mock.stop()
        time.sleep(1.0)
        mock = vehicle()
        restarted_with = len(offers)
        assert offers_grow(restarted_with + 2), f"{len(offers) - restarted_with} offers after the restart"
        assert radio.conn.reconnects == 1
    finally:
        radio.close()
        mock.stop()
    assert capfd.readouterr().out == ""


def test_timing_keeps_every_leg_inside_its_rounds_with_two_margins_to_spare():
    scenario = build_scenario(ScenarioOptions(hours=2.0))
    timing = plan_timing(scenario, speedup=5000.0)
    assert timing.margin_s == pytest.approx(100.0)  # 20 ms of wall time at 5000x
    legs = np.array(timing.legs, dtype=float) * timing.round_s
    moving = scenario.grid.distances > 0
    flight = scenario.grid.distances[moving] / timing.cruise_mps
    assert np.all(flight <= legs[moving] - 2 * timing.margin_s + 1e-6)
    assert timing.cruise_mps >= scenario.params.speed_mps
    assert timing.start_hold_s == pytest.approx(3 * timing.margin_s)
    # At real time the margin is the floor; a huge speedup is capped at a tenth of a leg.
    assert plan_timing(scenario, 1.0).margin_s == pytest.approx(2.0)
    assert plan_timing(scenario, 1e6).margin_s == pytest.approx(150.0)
    with pytest.raises(BadInput, match="--margin"):
        plan_timing(scenario, 1.0, margin_s=800.0)


def test_the_network_area_places_heads_at_the_cell_centres():
    scenario = build_scenario(ScenarioOptions(hours=1.0, area_w_km=10.0, area_h_km=10.0))
    area = NetworkArea.at(scenario.grid, *ORIGIN)
    heads = ReplayHeads.for_scenario(scenario, area.frame)
    heads.start(0, lambda offer: None)
    for cell in (0, 5, 15):
        lat, lon = area.centre_latlon(cell)
        offer = heads.feed_position(3_600_000, round(lat * 1e7), round(lon * 1e7))
        assert offer.cell == cell
        times, _, _irs = scenario.cell_buffers[cell]
        assert offer.event_times_s.tolist() == [t for t in times if t <= 3600.0]
