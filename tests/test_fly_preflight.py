"""What the flight waits for before takeoff, judged from what a vehicle reports."""

from __future__ import annotations

import pytest

from uavmon.fly.preflight import position_not_usable, storage_not_ready
from uavmon.mavlink.errors import MissionTransferFailed
from uavmon.mavlink.telemetry import Position, TelemetryState


def _position(lat: float, lon: float) -> Position:
    return Position(lat, lon, 1800.0, 0.0, 0.0, 0.0, 0.0, None, 1000, 1.0)


def test_a_vehicle_at_null_island_has_no_usable_position():
    # ArduCopter reports GLOBAL_POSITION_INT 0, 0 until its EKF uses GPS.
    state = TelemetryState(position=_position(0.0, 0.0), gps_fix_type=1, ekf_position_ok=False)
    reason = position_not_usable(state)
    assert reason is not None
    assert "3D fix" in reason and "EKF" in reason and "0, 0" in reason


def test_a_position_next_to_null_island_with_a_fix_is_not_usable_yet():
    # ArduPlane SITL, just booted, once reported 0.000297, -0.000004 with a 3D fix and its
    # EKF's flag up: the EKF origin was not set yet.
    state = TelemetryState(position=_position(0.000297, -0.000004), gps_fix_type=3, ekf_position_ok=True)
    assert "no EKF origin" in position_not_usable(state)


def test_no_report_at_all_is_not_usable():
    assert position_not_usable(TelemetryState()) == "no position report yet"


@pytest.mark.parametrize(("fix", "ekf"), [(3, True), (None, None), (6, None)])
def test_a_fix_with_the_ekf_on_it_is_usable(fix, ekf):
    state = TelemetryState(position=_position(0.29, 36.9), gps_fix_type=fix, ekf_position_ok=ekf)
    assert position_not_usable(state) is None


def test_the_ekf_without_absolute_position_holds_the_flight_even_with_a_fix():
    state = TelemetryState(position=_position(0.29, 36.9), gps_fix_type=3, ekf_position_ok=False)
    assert position_not_usable(state) == "EKF has no absolute position"


def _refused(detail: str, result: str | None) -> MissionTransferFailed:
    return MissionTransferFailed("upload of 3 mission items", detail, stage="count", result=result)


def test_storage_not_ready_is_the_zero_capacity_refusal_only():
    booting = _refused("MAV_MISSION_NO_SPACE (the vehicle said: Only 0 items are supported)",
                       "MAV_MISSION_NO_SPACE")
    too_big = _refused("MAV_MISSION_NO_SPACE (the vehicle said: Only 650 items are supported)",
                       "MAV_MISSION_NO_SPACE")
    other = _refused("MAV_MISSION_DENIED (the vehicle said: Only 0 items are supported)",
                     "MAV_MISSION_DENIED")
    assert storage_not_ready(booting)
    assert not storage_not_ready(too_big)  # a real limit: waiting would not help
    assert not storage_not_ready(other)
