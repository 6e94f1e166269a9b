"""The loop through its Python API, against an in-process mock whose own record is the ground
truth: the visits are the offline engine's exactly, the vehicle never waited for a waypoint
(its reached log shows every hold ending when the loop meant it to), and a full ArduPilot list
is replaced by a short one without losing the beat."""

from __future__ import annotations

import numpy as np
import pytest

from sitl_mock import MockVehicle
from uavmon.fly.loop import FlightLoop, FlyOptions
from uavmon.fly.replay_heads import HeadsRadio, ReplayHeads
from uavmon.geo.network import NetworkArea
from uavmon.mavlink import Vehicle
from uavmon.planners import make_planner
from uavmon.sim.batch import run_seed
from uavmon.sim.engine import fly as fly_offline
from uavmon.sim.scenario_options import ScenarioOptions, build_scenario

pytestmark = [pytest.mark.slow, pytest.mark.timeout(90)]
ORIGIN = (0.2930, 36.8990)
SPEEDUP = 400.0
MARGIN_S = 30.0  # 75 ms of wall time at 400x: generous even on a loaded machine


def fly_in_process(autopilot: str, planner: str, max_items: int = 649, speedup: float = SPEEDUP):
    scenario = build_scenario(ScenarioOptions(dataset="zebra:animals=60", hours=0.6, area_w_km=6.0,
                                              area_h_km=6.0, rows=3, cols=3))
    area = NetworkArea.at(scenario.grid, *ORIGIN)
    lat, lon = area.home_latlon()
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=autopilot, speedup=speedup,
                     home=(lat, lon, 1800.0)) as mock:
        heads_link = mock.add_link("udpin:127.0.0.1:0", max_stream_hz=200.0)
        heads = ReplayHeads.for_scenario(scenario, area.frame)
        radio = HeadsRadio(heads, f"udpout:127.0.0.1:{heads_link.rsplit(':', 1)[1]}", 8 / MARGIN_S)
        try:
            with Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}") as vehicle:
                loop = FlightLoop(vehicle, scenario, area, make_planner(planner, scenario.params),
                                  run_seed(0, 0), heads, FlyOptions(margin_s=MARGIN_S, speedup_hint=speedup,
                                                                    max_items=max_items))
                record = loop.fly()
        finally:
            radio.close()
        reached = list(mock.reached_log)
    offline = fly_offline(scenario, make_planner(planner, scenario.params), run_seed(0, 0))
    return scenario, loop, record, offline, reached


def same_visits(record, offline) -> None:
    assert [v.cell for v in record.visits] == [v.cell for v in offline.visits]
    assert [v.arrival_s for v in record.visits] == [v.arrival_s for v in offline.visits]
    for online, reference in zip(record.visits, offline.visits, strict=True):
        assert online.event_times_s.tolist() == reference.event_times_s.tolist()
    assert record.decisions == offline.decisions


def test_ardupilot_flies_the_offline_run_and_every_hold_ends_on_the_beat():
    # Half the others' speed: the timing is the point here, and the margin (30 s) must stay
    # well above a loaded machine's scheduling hiccups in wall time (150 ms at 200x).
    scenario, loop, record, offline, reached = fly_in_process("ardupilot", "mdp", speedup=SPEEDUP / 2)
    assert record.complete and record.short_visits == record.late_arrivals == record.restarts == 0, (
        record.short_visits, record.late_arrivals, record.restarts, record.idle_s)
    same_visits(record, offline)
    assert sum(record.idle_s) == 0.0 and record.readback["identical"], (record.idle_s, record.readback)
    # The mock's own log: each waypoint after the start is reached (its hold over) at its
    # visit's round end + the margin. ArduPilot keeps whole-second holds, so the loop rounds
    # each up: a hold ends up to 1 s after its beat, never before, give or take the loop's
    # arrival estimate (it sees the vehicle arrive within 1.5 acceptance radii of the centre).
    # The first leg began with a command (the start cell's hold is open-ended), a little later,
    # but its hold too is rewritten to end on its beat (see below), so it is held to the same.
    epoch_s = loop.clock.epoch_boot_ms / 1000.0
    hold_ends = np.array([t - epoch_s for seq, t in reached if seq >= 4])  # home, takeoff, speed, start
    planned = np.array([v.arrival_s + MARGIN_S for v in record.visits[1:len(hold_ends) + 1]])
    assert len(hold_ends) >= len(record.visits) - 2
    arrival_error_s = 1.5 * loop.options.accept_radius_m / record.timing.cruise_mps + 0.05
    # ArduCopter (and so the mock) starts a held waypoint's hold again when the list behind it
    # changes: the loop rewrites it with the rest of its hold, whole seconds rounded down from
    # when the write should land (three smoothed round trips, about half a second each at
    # 400x), until the beat: so a hold may also end up to a second early, give or take that
    # estimate.
    write_error_s = 1.0
    # And a write that a busy 2-core machine sends 10 ms late lands 2 s of flight late at 200x
    # (the full suite's load did that to one hold in about every other run).
    scheduling_s = 0.010 * loop.clock.speedup
    late = hold_ends[:len(planned)] - planned[:len(hold_ends)]
    on_beat = ((late >= -1.0 - write_error_s - arrival_error_s - scheduling_s)
               & (late <= 1.0 + arrival_error_s + scheduling_s))
    assert on_beat.all(), (arrival_error_s, late.round(3))
    # The reported path is the vehicle's: it starts at the start cell and ends by the horizon.
    assert record.path_t_s[0] == 0.0 and record.path_t_s[-1] <= scenario.horizon_s
    assert np.hypot(record.path_x_m[0] - scenario.grid.centres[0][0],
                    record.path_y_m[0] - scenario.grid.centres[0][1]) < 5.0


def test_px4_leaves_when_the_next_waypoint_arrives_and_keeps_its_list_short():
    _, loop, record, offline, _ = fly_in_process("px4", "freshness")  # it plans for the mission end
    assert record.complete and record.short_visits == record.late_arrivals == 0
    same_visits(record, offline)
    assert len(loop.rolling.on_board) == 3 and record.writes == record.decisions + 1


def test_a_full_ardupilot_list_is_replaced_by_a_short_one_that_keeps_the_hold():
    _, loop, record, offline, _ = fly_in_process("ardupilot", "random", max_items=6)
    assert loop.rolling.compactions >= 3
    assert record.complete and record.short_visits == record.late_arrivals == 0
    same_visits(record, offline)
