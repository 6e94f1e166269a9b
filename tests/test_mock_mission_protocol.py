"""The vehicle side of the mission protocol: every NACK and timeout, per flavour, over UDP.

Each case talks raw pymavlink to the mock so it can misbehave exactly as a lossy link or a
buggy ground station would, and checks the firmware's real answer.
"""

from __future__ import annotations

import pytest

from sitl_mock import MockVehicle, Timing
from sitl_mock.raw_gcs import RawGcs, waypoints

pytestmark = pytest.mark.timeout(30)
ACCEPTED, ERROR, UNSUPPORTED_FRAME, NO_SPACE, INVALID_SEQUENCE, DENIED, CANCELLED = 0, 1, 2, 4, 13, 14, 15
FAST = Timing(rerequest_floor_s=0.05, transfer_timeout_floor_s=0.4)


def vehicle(flavour: str, **kw) -> MockVehicle:
    return MockVehicle(autopilot=flavour, speedup=kw.pop("speedup", 20), timing=kw.pop("timing", FAST), **kw)


def mission(v: MockVehicle, count: int, **kw) -> list:
    return waypoints(v.home, count, with_home=v.flavour.name == "ardupilot", **kw)


@pytest.mark.parametrize(("flavour", "limit"), [("ardupilot", 650), ("px4", 1000)])
def test_no_space_over_the_item_limit(flavour: str, limit: int) -> None:
    with vehicle(flavour) as v:
        gcs = RawGcs(v.port())
        gcs.mav.mission_count_send(1, 1, limit + 1, 0)
        ack = gcs.wait("MISSION_ACK")
        assert ack is not None and ack.type == NO_SPACE
        if flavour == "ardupilot":
            assert f"Only {limit} items are supported" in gcs.texts()
        gcs.drain()
        items = waypoints(v.home, limit, with_home=flavour == "ardupilot", step_deg=1e-6)
        assert gcs.upload(items, timeout=20) == ACCEPTED  # exactly at the limit is fine
        assert len(v.mission_items()) == limit


def test_ardupilot_invalid_sequence_nack_then_transfer_continues() -> None:
    with vehicle("ardupilot") as v:
        gcs = RawGcs(v.port())
        items = mission(v, 4)
        gcs.mav.mission_count_send(1, 1, 4, 0)
        req = gcs.wait("MISSION_REQUEST")  # ArduPilot asks with the legacy request
        assert req is not None and req.seq == 0
        gcs.send_item(items[2])  # out of order
        ack = gcs.wait("MISSION_ACK")
        assert ack is not None and ack.type == INVALID_SEQUENCE
        for item in items:  # then the right ones: the upload still completes
            gcs.send_item(item)
        ack = gcs.wait("MISSION_ACK", where=lambda m: m.type != INVALID_SEQUENCE)
        assert ack is not None and ack.type == ACCEPTED
        assert [i.command for i in v.mission_items()] == [16, 22, 16, 16]


@pytest.mark.slow
def test_px4_drops_out_of_order_items_and_re_requests_every_250_ms() -> None:
    with vehicle("px4", speedup=1, timing=Timing()) as v:
        gcs = RawGcs(v.port())
        items = mission(v, 3)
        gcs.mav.mission_count_send(1, 1, 3, 0)
        first = gcs.wait("MISSION_REQUEST_INT")
        assert first is not None and first.seq == 0
        gcs.send_item(items[1])  # wrong seq: no NACK, just asked again
        again = gcs.wait(["MISSION_REQUEST_INT", "MISSION_ACK"])
        assert again is not None and again.get_type() == "MISSION_REQUEST_INT" and again.seq == 0
        gap_ms = (again._timestamp - first._timestamp) * 1000
        assert 150 < gap_ms < 600
        assert gcs.upload(items) == ACCEPTED


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_unsupported_frame_aborts_and_keeps_old_mission(flavour: str) -> None:
    with vehicle(flavour) as v:
        gcs = RawGcs(v.port())
        old = mission(v, 3)
        assert gcs.upload(old) == ACCEPTED
        before = v.mission_items()
        bad = mission(v, 5)
        bad[3] = bad[3].__class__(**{**bad[3].__dict__, "frame": 1})  # MAV_FRAME_LOCAL_NED
        assert gcs.upload(bad) == UNSUPPORTED_FRAME
        assert v.mission_items() == before


@pytest.mark.parametrize(("flavour", "answer"), [("ardupilot", DENIED), ("px4", ERROR)])
def test_second_gcs_mid_transfer_is_refused(flavour: str, answer: int) -> None:
    with vehicle(flavour) as v:
        first, second = RawGcs(v.port()), RawGcs(v.port(), sysid=200)
        items = mission(v, 4)
        first.mav.mission_count_send(1, 1, 4, 0)
        assert first.wait(["MISSION_REQUEST", "MISSION_REQUEST_INT"]) is not None
        second.mav.mission_count_send(1, 1, 2, 0)
        ack = second.wait("MISSION_ACK")
        assert ack is not None and ack.type == answer and ack.target_system == 200
        assert first.upload(items) == ACCEPTED  # the first one is still served
        assert len(v.mission_items()) == 4


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.slow
def test_item_outside_fence_or_above_altitude_limit_is_denied(flavour: str) -> None:
    with vehicle(flavour, alt_limit_m=100.0) as v:
        gcs = RawGcs(v.port())
        lat, lon = v.home[0], v.home[1]
        d = 0.001
        fence = [(lat - d, lon - d), (lat - d, lon + d), (lat + d, lon + d), (lat + d, lon - d)]
        fence_items = [waypoints(v.home, 1, takeoff=False)[0].__class__(
            seq=i, frame=0, command=5001, param1=4.0, x=round(a * 1e7), y=round(b * 1e7), mission_type=1)
            for i, (a, b) in enumerate(fence)]
        assert gcs.upload(fence_items, mission_type=1) == ACCEPTED
        good = mission(v, 4, step_deg=0.0001)
        assert gcs.upload(good) == ACCEPTED
        kept = v.mission_items()

        outside = mission(v, 8, step_deg=0.0002)  # item 7 is ~0.0014 deg north: outside
        assert gcs.upload(outside) == DENIED
        assert any("outside the inclusion fence" in t for t in gcs.texts())
        assert v.mission_items() == kept

        too_high = mission(v, 4, step_deg=0.0001, alt=150.0)
        assert gcs.upload(too_high) == DENIED
        assert any("above altitude limit 100 m" in t for t in gcs.texts())
        assert v.mission_items() == kept


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_stalled_upload_times_out_and_keeps_old_mission(flavour: str) -> None:
    with vehicle(flavour) as v:
        gcs = RawGcs(v.port())
        assert gcs.upload(mission(v, 3)) == ACCEPTED
        kept = v.mission_items()
        new = mission(v, 6)
        gcs.mav.mission_count_send(1, 1, 6, 0)
        for seq in range(2):  # send two items, then go silent
            req = gcs.wait(["MISSION_REQUEST", "MISSION_REQUEST_INT"], where=lambda m, s=seq: m.seq == s)
            assert req is not None
            gcs.send_item(new[seq])
        if flavour == "ardupilot":
            ack = gcs.wait("MISSION_ACK", timeout=5)
            assert ack is not None and ack.type == CANCELLED
            assert "Mission upload timeout" in gcs.texts()
        else:
            assert "Operation timeout" in gcs.texts(timeout=5)  # PX4 gives up without an ACK
        assert v.mission_items() == kept
        gcs.drain()
        assert gcs.upload(new) == ACCEPTED  # and the protocol is free again


def test_ardupilot_truncating_upload_mirrors_real_firmware_on_a_stall() -> None:
    with vehicle("ardupilot", truncating_upload=True) as v:
        gcs = RawGcs(v.port())
        assert gcs.upload(mission(v, 6)) == ACCEPTED
        new = mission(v, 4, alt=33.0)
        gcs.mav.mission_count_send(1, 1, 4, 0)
        for seq in range(3):
            assert gcs.wait("MISSION_REQUEST", where=lambda m, s=seq: m.seq == s) is not None
            gcs.send_item(new[seq])
        ack = gcs.wait("MISSION_ACK", timeout=5)
        assert ack is not None and ack.type == CANCELLED
        on_board = v.mission_items()
        assert len(on_board) == 4  # truncated at MISSION_COUNT
        assert [i.z for i in on_board[1:3]] == [33.0, 33.0] and on_board[3].z == 20.0  # new, new, old


def test_ardupilot_partial_write_appends_one_item() -> None:
    with vehicle("ardupilot") as v:
        gcs = RawGcs(v.port())
        items = mission(v, 4)
        assert gcs.upload(items) == ACCEPTED
        extra = waypoints(v.home, 5, with_home=True)[4]
        gcs.mav.mission_write_partial_list_send(1, 1, 4, 4, 0)
        req = gcs.wait("MISSION_REQUEST")
        assert req is not None and req.seq == 4
        gcs.send_item(extra)
        ack = gcs.wait("MISSION_ACK")
        assert ack is not None and ack.type == ACCEPTED
        assert len(v.mission_items()) == 5
        gcs.mav.mission_write_partial_list_send(1, 1, 7, 8, 0)  # beyond the end: rejected
        ack = gcs.wait("MISSION_ACK")
        assert ack is not None and ack.type == ERROR


def test_px4_duplicate_last_item_after_completion_is_acked_again() -> None:
    with vehicle("px4") as v:
        gcs = RawGcs(v.port())
        items = mission(v, 3)
        assert gcs.upload(items) == ACCEPTED
        gcs.send_item(items[-1])  # our ACK "was lost": the GCS repeats its last item
        ack = gcs.wait("MISSION_ACK")
        assert ack is not None and ack.type == ACCEPTED


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_fence_and_rally_lists_round_trip(flavour: str) -> None:
    with vehicle(flavour) as v:
        gcs = RawGcs(v.port())
        rally = [waypoints(v.home, 1, takeoff=False)[0].__class__(
            seq=i, frame=3, command=5100, x=round((v.home[0] + 0.0001 * i) * 1e7), y=round(v.home[1] * 1e7),
            z=30.0, mission_type=2) for i in range(3)]
        assert gcs.upload(rally, mission_type=2) == ACCEPTED
        back = gcs.download(mission_type=2)
        assert back is not None and [(m.command, m.x) for m in back] == [(5100, r.x) for r in rally]
        gcs.mav.mission_clear_all_send(1, 1, 2)
        ack = gcs.wait("MISSION_ACK")
        assert ack is not None and ack.type == ACCEPTED
        assert v.mission_items(2) == []


@pytest.mark.slow
def test_fence_given_at_start_refuses_items_outside_it() -> None:
    home = (0.2930, 36.8990, 1800.0)
    d = 0.0005
    square = [(home[0] - d, home[1] - d), (home[0] - d, home[1] + d), (home[0] + d, home[1] + d),
              (home[0] + d, home[1] - d)]
    with MockVehicle(autopilot="px4", home=home, fence=square, timing=FAST) as v:
        gcs = RawGcs(v.port())
        assert gcs.upload(mission(v, 3, step_deg=0.0001)) == ACCEPTED
        assert gcs.upload(mission(v, 6, step_deg=0.0002)) == DENIED  # item 3 is 0.0006 deg out
        assert any("Mission item 3 outside the inclusion fence" in t for t in gcs.texts())
        assert len(v.mission_items()) == 3


def test_px4_takes_commands_only_in_their_frame_class() -> None:
    with vehicle("px4") as v:
        gcs = RawGcs(v.port())
        items = mission(v, 3)
        speed_in_global = items[2].__class__(2, 6, 178, param1=1.0, param2=8.0)
        assert gcs.upload([*items[:2], speed_in_global]) == 3  # MAV_MISSION_UNSUPPORTED
        speed_as_do = items[2].__class__(2, 2, 178, param1=1.0, param2=8.0)
        rtl = items[2].__class__(3, 2, 20)
        assert gcs.upload([*items[:2], speed_as_do, rtl]) == ACCEPTED
