"""The link itself against the mock: heartbeat loss and return (with reboot detection),
timeouts on vehicle time, MAVLink 2 signing, TCP, and ignoring other ground stations."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable

import pytest

from sitl_mock import MockVehicle, free_tcp_port, free_udp_port
from tests.serial_radio import SerialRadio
from uavmon.mavlink import LinkTimeout, MissionTransferFailed, TransferSettings, Vehicle
from uavmon.mavlink.signing import parse_key_hex
from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.items import CMD_NAV_WAYPOINT, MissionItem, encode_deg

pytestmark = pytest.mark.timeout(60)
KEY_HEX = "5a" * 16 + "c3" * 16


def one_waypoint(home) -> list[MissionItem]:
    return [MissionItem(0, 6, CMD_NAV_WAYPOINT, x=encode_deg(home[0] + 0.001),
                        y=encode_deg(home[1]), z=30.0)]


class LossWatch:
    """What the link told of the vehicle going and coming back, in order."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.events: list[str] = []
        self.lost, self.back = threading.Event(), threading.Event()
        vehicle.link.on_lost(lambda: (self.events.append("lost"), self.lost.set()))
        vehicle.link.on_regained(lambda rebooted: (self.events.append(f"back rebooted={rebooted}"),
                                                   self.back.set()))
        vehicle.wait_until(lambda s: vehicle.link.clock.rate() is not None, 10, "a measured speedup")
        self.link = vehicle.link

    def through_an_absence(self, go: Callable[[], object], come_back: Callable[[], object],
                           rebooted: bool) -> None:
        """`go()`: the loss is seen while away, and our heartbeat goes on meanwhile (the link is
        not held up); `come_back()`: the vehicle is back, rebooted or not."""
        go()
        assert self.lost.wait(8), "the loss was not seen while the vehicle was away"
        sent = self.link.stats.sent
        assert not self.back.wait(1.5) and self.link.stats.sent > sent
        come_back()
        assert self.back.wait(10) and self.link.vehicle_connected
        assert self.events == ["lost", f"back rebooted={rebooted}"]


def restarted(link: str, port: int) -> MockVehicle:
    return MockVehicle(links=[f"{link}in:127.0.0.1:{port}"], autopilot="ardupilot", speedup=10).start()


@pytest.mark.slow
def test_heartbeat_loss_is_detected_and_a_rebooted_vehicle_is_rejoined():
    port = free_udp_port()
    mock = restarted("udp", port)
    vehicle = Vehicle.connect(f"udpout:127.0.0.1:{port}", timeout_s=10, heartbeat_timeout_s=1.0)
    try:
        vehicle.upload_mission(one_waypoint(mock.home))
        watch = LossWatch(vehicle)
        assert vehicle.link.clock.rate() == pytest.approx(10, rel=0.3)
        mock.stop()  # the vehicle dies: its clock stops, so only the wall-clock fallback can tell
        t0 = time.monotonic()
        assert watch.lost.wait(5)
        assert time.monotonic() - t0 < 2.0 and not vehicle.connected
        mock = restarted("udp", port)
        assert watch.back.wait(10) and vehicle.connected
        assert watch.events == ["lost", "back rebooted=True"]
        assert vehicle.missions.known() is None  # forgotten: a rebooted vehicle is asked again
    finally:
        vehicle.close()
        mock.stop()


def test_a_tcp_vehicle_that_goes_away_is_lost_while_away_and_rejoined_quietly(capfd):
    # The reconnect must neither hold the link while the peer is away (the heartbeat and the
    # loss check wait on it) nor print on stdout, which is for results.
    port = free_tcp_port()
    with contextlib.ExitStack() as cleanup:
        mock = restarted("tcp", port)
        cleanup.callback(mock.stop)
        vehicle = Vehicle.connect(f"tcp:127.0.0.1:{port}", timeout_s=10, heartbeat_timeout_s=1.0)
        cleanup.callback(vehicle.close)
        LossWatch(vehicle).through_an_absence(
            mock.stop,  # the peer closes: refused until it listens again
            lambda: cleanup.callback(restarted("tcp", port).stop), rebooted=True)
        assert vehicle.link.conn.reconnects == 1
    assert capfd.readouterr().out == ""


def test_a_serial_radio_unplugged_and_plugged_back_is_lost_then_rejoined_quietly(tmp_path, capfd):
    # Named as udev names a radio (/dev/serial/by-id/...): plugged back, the same name leads
    # to the new device. The vehicle stayed up: it did not reboot.
    by_id = tmp_path / "usb-radio-if00"
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=10) as mock, \
            contextlib.ExitStack() as cleanup:

        def plug_in() -> SerialRadio:
            radio = cleanup.enter_context(SerialRadio(mock.port()))
            by_id.unlink(missing_ok=True)
            by_id.symlink_to(radio.path)
            return radio

        first = plug_in()
        vehicle = Vehicle.connect(f"{by_id},57600", timeout_s=10, heartbeat_timeout_s=1.0)
        cleanup.callback(vehicle.close)
        LossWatch(vehicle).through_an_absence(first.unplug, plug_in, rebooted=False)
        assert vehicle.link.conn.reopens == 1
    assert capfd.readouterr().out == ""


def test_waits_on_vehicle_behaviour_run_on_vehicle_time():
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="px4", speedup=100) as mock:
        vehicle = Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}", timeout_s=10)
        try:
            t0 = time.monotonic()
            with pytest.raises(LinkTimeout, match=r"after 30\.\d s vehicle time \(\d\.\d s wall\)"):
                vehicle.wait_until(lambda s: False, 30.0, "something that never happens")
            assert time.monotonic() - t0 < 5.0  # 30 vehicle seconds at 100x, not 30 wall seconds
        finally:
            vehicle.close()


def test_signed_link_works_and_the_key_stays_out_of_the_tlog(tmp_path):
    key = parse_key_hex(KEY_HEX)
    tlog = tmp_path / "signed.tlog"
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=20,
                     signing_key=key.secret) as mock:
        connect = f"udpout:127.0.0.1:{mock.port()}"
        with Vehicle.connect(connect, timeout_s=10, signing_key=key, tlog=str(tlog)) as vehicle:
            vehicle.upload_mission(one_waypoint(mock.home), verify=True)
        assert len(mock.mission_items()) == 2
        data = tlog.read_bytes()
        assert key.secret not in data and KEY_HEX.encode() not in data
        log = mavutil.mavlink_connection(str(tlog))
        ours = [m for m in iter(log.recv_msg, None) if m.get_srcSystem() == 255]
        signed = [bytes(m.get_msgbuf())[0] == 0xFD and bytes(m.get_msgbuf())[2] & 0x01 for m in ours]
        assert ours and all(signed)  # MAVLink 2 frames with the SIGNED incompat flag
        # Without the key, the vehicle still talks but refuses the mission write, and says so
        # (once a second per message type: the refusal of connect's own requests just before
        # does not silence it, however fast the six tries on loopback give up). Its boot is over
        # first, so a late boot text ("EKF3 IMU0 is using GPS") is not its last word.
        assert mock.wait_for(lambda v: v.sim_time > v.prearm_s + 1.0, 30)
        with Vehicle.connect(connect, timeout_s=10, transfer=TransferSettings(0.5, 5)) as stranger:
            with pytest.raises(MissionTransferFailed) as err:
                stranger.upload_mission(one_waypoint(mock.home) * 2)
            message = str(err.value)
            assert "no request for the first item after 6 MISSION_COUNT sends" in message
            assert "(the vehicle said: Rejected unsigned" in message
            assert "Rejected unsigned MISSION_COUNT" in message
            assert message.endswith("the vehicle kept its previous mission (it never asked for an item)")
        assert len(mock.mission_items()) == 2


def test_wrong_key_gives_a_clear_connection_error():
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="px4", speedup=20,
                     signing_key=parse_key_hex(KEY_HEX).secret) as mock:
        wrong = parse_key_hex("11" * 32)
        with pytest.raises(LinkTimeout, match="wrong signature"):
            Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}", timeout_s=1.0, signing_key=wrong)


def test_tcp_link_and_other_ground_stations_are_ignored():
    port = free_tcp_port()
    with (MockVehicle(links=[f"tcpin:127.0.0.1:{port}"], autopilot="px4", speedup=20) as mock,
          Vehicle.connect(f"tcp:127.0.0.1:{port}", timeout_s=10) as vehicle):
        other_gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=254,
                                               source_component=190)
        try:
            other_gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 4)
            vehicle.upload_mission(one_waypoint(mock.home), verify=True)
            assert vehicle.identity.sysid == 1 and vehicle.identity.compid == 1
            assert len(mock.mission_items()) == 1
        finally:
            other_gcs.close()
