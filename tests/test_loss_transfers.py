"""Mission transfers through the lossy proxy: the ground-station layer against the mock, each
checked by a loss-free read-back over the mock's second link (and the mock's own lists).

Per-item timeouts are 0.1 s (loopback answers in well under a millisecond) and the mock's
re-requests are floored at 20 ms, so a 200-item transfer at 20 % loss takes seconds, not a
minute; the protocol paths are the same as with the defaults.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager

import pytest

from sitl_mock import MockVehicle, Timing
from sitl_mock.link_faults import Faults
from sitl_mock.lossy_proxy import LossyProxy
from sitl_mock.raw_gcs import RawGcs, waypoints
from uavmon.mavlink import CommandSettings, MissionTransferFailed, TransferSettings, Vehicle
from uavmon.mavlink.link_quality import LossMeter, resend_budget
from uavmon.mavlink.mission_transfers import list_difference
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem

pytestmark = pytest.mark.timeout(90)
FAST = TransferSettings(item_timeout_s=0.1)
MOCK_TIMING = Timing(rerequest_floor_s=0.02)


class Rig:
    """A mock with two links: one behind a lossy proxy for the ground station under test, one
    direct for the loss-free read-back that checks what really is on board."""

    def __init__(self, stack: ExitStack, flavour: str, faults: Faults, seed: int = 0,
                 truncating: bool = False, transfer: TransferSettings = FAST) -> None:
        self.mock = stack.enter_context(MockVehicle(
            links=["udpin:127.0.0.1:0", "udpin:127.0.0.1:0"], autopilot=flavour, speedup=50,
            timing=MOCK_TIMING, truncating_upload=truncating))
        self.proxy = stack.enter_context(LossyProxy(("127.0.0.1", self.mock.port(0)), forward=faults,
                                                    reverse=faults, seed=seed))
        self.vehicle = stack.enter_context(Vehicle.connect(f"udpout:127.0.0.1:{self.proxy.port}",
                                                           timeout_s=10, transfer=transfer))
        self.home_offset = 1 if flavour == "ardupilot" else 0
        self._stack = stack

    def read_back(self) -> list[MissionItem]:
        """The mission as a second, loss-free ground station reads it (home stripped)."""
        gcs = RawGcs(self.mock.port(1), sysid=250)
        self._stack.callback(gcs.close)
        got = gcs.download(timeout=3.0)
        assert got is not None, "the direct link could not read the mission"
        items = [MissionItem(seq=m.seq, frame=m.frame, command=m.command, param1=m.param1,
                             param2=m.param2, param3=m.param3, param4=m.param4, x=m.x, y=m.y, z=m.z)
                 for m in got]
        assert [(i.x, i.y, i.z) for i in items] == [(i.x, i.y, i.z) for i in self.mock.mission_items()]
        return items[self.home_offset:]

    def holds(self, items: list[MissionItem]) -> bool:
        return list_difference(items, self.read_back(), self.vehicle.flavour) is None


def mission(home, count: int, alt: float = 20.0) -> list[MissionItem]:
    return waypoints(home, count, alt=alt)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.slow
def test_a_200_item_upload_at_20_percent_loss_each_way_succeeds(flavour):
    with ExitStack() as stack:
        rig = Rig(stack, flavour, Faults(loss=0.2), seed=11)
        items = mission(rig.mock.home, 200)
        rig.vehicle.upload_mission(items)
        assert rig.holds(items)
        stats = rig.proxy.stats()
        assert stats["forward"]["dropped"] > 20 and stats["reverse"]["dropped"] > 20  # ACKs included
        assert rig.vehicle.missions.known() is not None


@pytest.mark.parametrize("flavour, big", [("ardupilot", False), ("px4", True)])
@pytest.mark.slow
def test_downloads_under_loss_return_exactly_what_is_on_board(flavour, big):
    with ExitStack() as stack:
        rig = Rig(stack, flavour, Faults(loss=0.2), seed=5)
        items = mission(rig.mock.home, 20)
        rig.vehicle.upload_mission(items)
        for _ in range(2):
            got = rig.vehicle.download_mission().items
            assert list_difference(items, got, rig.vehicle.flavour) is None
        assert rig.vehicle.protocol.resends > 0
        if big:
            rig.proxy.set_faults(forward=Faults(loss=0.05), reverse=Faults(loss=0.05))
            big_mission = mission(rig.mock.home, 200, alt=30.0)
            rig.vehicle.upload_mission(big_mission)
            got = rig.vehicle.download_mission().items
            assert list_difference(big_mission, got, rig.vehicle.flavour) is None
            assert rig.holds(big_mission)


@pytest.mark.parametrize("flavour, truncating", [("px4", False), ("ardupilot", True)])
@pytest.mark.slow
def test_a_hostile_link_never_leaves_a_mission_the_ground_station_does_not_know_about(flavour, truncating):
    """Loss, duplicates, reordering and delay together; ArduPilot overwriting in place as the
    real firmware does. After each upload the vehicle holds the new mission (success) or the
    one before (the error says it was kept or restored), or the error says it is incomplete."""
    faults = Faults(loss=0.2, duplicate=0.05, reorder=0.05, delay=0.005, jitter=0.003, hold=0.02)
    with ExitStack() as stack:
        rig = Rig(stack, flavour, faults, seed=3, truncating=truncating)
        before: list[MissionItem] = []
        outcomes = []
        for round_ in range(4):
            items = mission(rig.mock.home, 20 + 5 * round_, alt=20.0 + round_)
            try:
                rig.vehicle.upload_mission(items)
            except MissionTransferFailed as failure:
                state = failure.vehicle_state
                outcomes.append("failed")
                if "INCOMPLETE" in state:
                    before = rig.read_back()
                    continue
                assert "kept its previous" in state or "restored on the vehicle and read back" in state
                assert rig.holds(before)
            else:
                outcomes.append("ok")
                assert rig.holds(items)
                before = items
        assert outcomes.count("ok") >= 2


def test_a_dead_uplink_fails_with_a_clear_timeout_after_the_retry_budget():
    with ExitStack() as stack:
        rig = Rig(stack, "px4", Faults())
        first = mission(rig.mock.home, 10)
        rig.vehicle.upload_mission(first)

        def kill_uplink(done: int, _total: int) -> None:
            if done == 30:
                rig.proxy.set_faults(forward=Faults(loss=1.0))

        with pytest.raises(MissionTransferFailed) as caught:
            rig.vehicle.upload_mission(mission(rig.mock.home, 60, alt=25.0), progress=kill_uplink)
        text = str(caught.value)
        # item 30 went out after the uplink died: the vehicle asks for it again and again
        assert "60 mission items failed: no request for item 31 after item 30 was sent 6 times" in text
        assert text.endswith("the vehicle kept its previous mission (PX4 applies an upload only once "
                             "it is complete)")
        assert caught.value.retries == 5 and rig.holds(first)


def test_the_resend_budget_follows_the_measured_loss():
    assert resend_budget(5, 30, None, 1e-6) == 5 and resend_budget(5, 30, 0.0, 1e-6) == 5
    assert resend_budget(5, 30, 0.05, 1e-6) == 5
    assert resend_budget(5, 30, 0.2, 1e-6) == 13  # 0.36 ** 14 < 1e-6
    assert resend_budget(5, 30, 0.6, 1e-6) == 30
    meter = LossMeter()
    sent = [seq % 256 for seq in range(3000)]
    kept = [seq for i, seq in enumerate(sent) if i % 5]  # every fifth frame lost
    for seq in kept[:10]:
        meter.update(seq)
    assert meter.loss() is None  # too few frames to say
    late = kept[10:]
    late[100], late[103] = late[103], late[100]  # reordered
    for seq in late:
        meter.update(seq)
        if seq % 7 == 0:
            meter.update(seq)  # duplicated
    assert meter.loss() == pytest.approx(0.2, abs=0.01)
    meter.restart()
    assert meter.loss() is None


def test_a_mission_count_nack_is_reported_with_its_reason():
    with ExitStack() as stack:
        rig = Rig(stack, "ardupilot", Faults(loss=0.05))
        with pytest.raises(MissionTransferFailed) as caught:
            rig.vehicle.upload_mission(mission(rig.mock.home, 700))
        assert caught.value.result == mavlink.enums["MAV_MISSION_RESULT"][mavlink.MAV_MISSION_NO_SPACE].name
        # Its reason is the text sent beside the NACK; when loss took that text, none is given
        # (never a text from earlier in the exchange, such as "EKF3 IMU0 is using GPS").
        message = str(caught.value)
        assert ("the vehicle said" not in message
                or "(the vehicle said: Only 650 items are supported);" in message)


@pytest.mark.slow
def test_appends_under_loss_leave_exactly_what_the_ground_station_believes():
    """ArduPilot's one-item partial writes, as the loop appends waypoints: a lost ACK is settled
    by reading back the count and that item; a failed write leaves the list as it was."""
    with ExitStack() as stack:
        rig = Rig(stack, "ardupilot", Faults(loss=0.2), seed=8)
        believed = mission(rig.mock.home, 3)
        rig.vehicle.upload_mission(believed)
        failures = 0
        for k in range(25):
            extra = mission(rig.mock.home, 5 + k, alt=40.0)[-1]
            try:
                believed = rig.vehicle.append_mission([extra])
            except MissionTransferFailed:
                failures += 1
            assert list_difference(believed, rig.vehicle.missions.known(), rig.vehicle.flavour) is None
        assert rig.holds(believed) and len(believed) >= 3 + 25 - failures


@contextmanager
def _round_trip_run(flavour: str, faults: Faults, seed: int) -> Iterator[Rig]:
    """An upload and a download of 40 items with the default transfer settings (a first
    timeout of 0.5 s), checked against the loss-free read-back."""
    with ExitStack() as stack:
        rig = Rig(stack, flavour, faults, seed=seed, transfer=TransferSettings())
        items = mission(rig.mock.home, 40)
        rig.vehicle.upload_mission(items)
        got = rig.vehicle.download_mission().items
        assert list_difference(items, got, rig.vehicle.flavour) is None and rig.holds(items)
        yield rig


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.slow
def test_resends_on_a_fast_lossy_link_wait_what_its_round_trip_needs(flavour):
    """Loopback through a relay losing 10 % and duplicating 2 %: after the first exchanges the
    protocol waits far less than the fixed 0.5 s of old before it resends, and it did resend;
    a command on the same link waits what the transfers measured, not its fixed 1 s."""
    first = TransferSettings().item_timeout_s
    with _round_trip_run(flavour, Faults(loss=0.1, duplicate=0.02), seed=3) as rig:
        protocol = rig.vehicle.protocol
        waits, expired = list(protocol.waits), list(protocol.expired)
        state = rig.vehicle.link.resend_timer.state()
        assert state.samples >= 20  # round trips measured (a resent request gives none)
        assert protocol.resends > 0 and len(expired) >= protocol.resends
        assert all(rig.vehicle.link.resend_timer.floor_s <= w <= first for w in waits)
        # Loopback answers in milliseconds (tens on a loaded machine): the waits follow, well
        # under the fixed value of old, and so did the resends themselves.
        assert statistics.median(waits[10:]) < first / 2
        assert statistics.median(expired) < first / 2
        commands = rig.vehicle.commands
        commands.long(mavlink.MAV_CMD_REQUEST_MESSAGE, [float(mavlink.MAVLINK_MSG_ID_SYSTEM_TIME)])
        assert commands.waits[0] < CommandSettings().timeout_s / 2


@pytest.mark.slow
def test_resends_on_a_slow_link_never_come_before_its_round_trip():
    """The same through a relay that holds every datagram 40 ms each way: every wait is at least
    the 80-ms round trip (none resends what is merely on its way), and still below 0.5 s."""
    first = TransferSettings().item_timeout_s
    with _round_trip_run("ardupilot", Faults(loss=0.1, delay=0.04), seed=4) as rig:
        waits = list(rig.vehicle.protocol.waits)
        assert rig.vehicle.link.resend_timer.state().srtt_s >= 0.08
        assert min(waits) >= 0.08
        assert statistics.median(waits[10:]) < first
