"""Several links at once, telemetry content, parameters: what any GCS reads off the mock."""

from __future__ import annotations

import socket
import time

import pytest

from sitl_mock import MockVehicle, free_tcp_port
from sitl_mock.raw_gcs import RawGcs, waypoints
from uavmon.mavlink.wire import mavlink

pytestmark = pytest.mark.timeout(30)


class TcpGcs:
    """A ground station on a TCP stream (what QGroundControl does with tcp:5760)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.sock.settimeout(0.2)
        self.codec = mavlink.MAVLink(None, srcSystem=254, srcComponent=190)
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self.inbox: list[mavlink.MAVLink_message] = []

    def send(self, msg: mavlink.MAVLink_message) -> None:
        self.sock.sendall(msg.pack(self.codec))
        self.codec.seq = (self.codec.seq + 1) % 256

    def wait(self, kind: str, timeout: float = 3.0, where=lambda m: True) -> mavlink.MAVLink_message | None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for i, msg in enumerate(self.inbox):
                if msg.get_type() == kind and where(msg):
                    return self.inbox.pop(i)
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            self.inbox.extend(self.parser.parse_buffer(data) or [])
        return None


def test_udp_and_tcp_links_served_independently() -> None:
    with MockVehicle(links=["udpin:127.0.0.1:0", "tcpin:127.0.0.1:0"], autopilot="px4", speedup=20) as v:
        udp = RawGcs(v.port(0))
        tcp = TcpGcs(socket.create_connection(("127.0.0.1", v.port(1)), timeout=2))
        tcp.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
        assert udp.wait("HEARTBEAT") is not None and tcp.wait("HEARTBEAT") is not None
        # a command on TCP is answered on TCP only
        tcp.send(mavlink.MAVLink_command_long_message(1, 1, 31000, 0, 0, 0, 0, 0, 0, 0, 0))
        ack = tcp.wait("COMMAND_ACK")
        assert ack is not None and ack.result == 3 and ack.target_system == 254
        assert udp.wait("COMMAND_ACK", timeout=0.5) is None
        # a mission written over UDP is read back over TCP
        items = waypoints(v.home, 3)
        assert udp.upload(items) == 0
        tcp.send(mavlink.MAVLink_mission_request_list_message(1, 1, 0))
        count = tcp.wait("MISSION_COUNT")
        assert count is not None and count.count == 3
        # and STATUSTEXT goes to both
        v.statustext("hello both links")
        assert udp.wait("STATUSTEXT", where=lambda m: m.text == "hello both links") is not None
        assert tcp.wait("STATUSTEXT", where=lambda m: m.text == "hello both links") is not None
        tcp.sock.close()
        udp.close()


def test_tcp_client_link_connects_out_and_reconnects() -> None:
    port = free_tcp_port()
    server = socket.create_server(("127.0.0.1", port))
    server.settimeout(5)
    with MockVehicle(links=[f"tcp:127.0.0.1:{port}"], autopilot="ardupilot", speedup=10) as v:
        for _ in range(2):
            conn, _ = server.accept()
            gcs = TcpGcs(conn)
            assert gcs.wait("HEARTBEAT") is not None
            conn.close()  # the GCS goes away; the vehicle dials again
        assert v.loop_error is None
    server.close()


def test_mission_current_telemetry_per_flavour() -> None:
    with MockVehicle(autopilot="ardupilot", speedup=20) as ap, MockVehicle(autopilot="px4", speedup=20) as px:
        ap_gcs, px_gcs = RawGcs(ap.port()), RawGcs(px.port())
        assert ap_gcs.upload(waypoints(ap.home, 6, with_home=True)) == 0
        assert px_gcs.upload(waypoints(px.home, 6)) == 0
        ap_gcs.mav.request_data_stream_send(1, 1, 2, 2, 1)  # EXTENDED_STATUS
        current = ap_gcs.wait("MISSION_CURRENT", where=lambda m: m.total == 5)
        # ArduCopter reports seq 0 until a navigation command is loaded (SITL), NOT_STARTED
        assert current is not None and current.seq == 0 and current.mission_state == 2
        current = px_gcs.wait("MISSION_CURRENT", where=lambda m: m.total == 6)
        assert current is not None and current.seq == 0 and current.mission_state == 2
        for gcs in (ap_gcs, px_gcs):
            assert gcs.command(512, 245) == 0  # EXTENDED_SYS_STATE on request
            state = gcs.wait("EXTENDED_SYS_STATE")
            assert state is not None and state.landed_state == 1  # on the ground
            assert gcs.command(410) == 0  # GET_HOME_POSITION
            home = gcs.wait("HOME_POSITION")
            assert home is not None and home.latitude == round(ap.home[0] * 1e7)
            gcs.close()


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_param_list_and_set_changes_behaviour(flavour: str) -> None:
    name = "WPNAV_SPEED" if flavour == "ardupilot" else "MPC_XY_CRUISE"
    value = 1200.0 if flavour == "ardupilot" else 12.0
    with MockVehicle(autopilot=flavour, speedup=10) as v:
        gcs = RawGcs(v.port())
        gcs.mav.param_request_list_send(1, 1)
        first = gcs.wait("PARAM_VALUE")
        assert first is not None and first.param_count == len(v.params.order)
        listed = [first] + [m for _ in range(len(v.params.order) - 1) if (m := gcs.wait("PARAM_VALUE"))]
        assert sorted(m.param_index for m in listed) == list(range(len(v.params.order)))
        gcs.mav.param_set_send(1, 1, name.encode(), value, 9)
        echo = gcs.wait("PARAM_VALUE", where=lambda m: m.param_id == name)
        assert echo is not None and echo.param_value == value  # the vehicle echoes what it now holds
        assert v.flight.perf.cruise == pytest.approx(12.0)
        gcs.close()


def test_px4_repeats_item_reached_ardupilot_skips_final_land() -> None:
    with MockVehicle(autopilot="px4", speedup=100, prearm_s=0.2) as px:
        gcs = RawGcs(px.port())
        assert gcs.upload(waypoints(px.home, 2, step_deg=0.0001)) == 0
        px.wait_for(lambda veh: veh.sim_time > 0.5, 3)
        assert gcs.command(400, 1) == 0 and gcs.command(176, 1, 4, 4) == 0
        seen = []
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and seen.count(1) < 4:
            msg = gcs.wait("MISSION_ITEM_REACHED", timeout=1)
            if msg is not None:
                seen.append(msg.seq)
        assert seen.count(1) >= 4  # reached item 1, and told again
        gcs.close()
    with MockVehicle(autopilot="ardupilot", speedup=100, prearm_s=0.2) as ap:
        gcs = RawGcs(ap.port())
        items = waypoints(ap.home, 3, with_home=True, step_deg=0.0001)
        items.append(items[2].__class__(3, 3, 21, x=items[2].x, y=items[2].y, z=0.0))  # then LAND
        assert gcs.upload(items) == 0
        ap.wait_for(lambda veh: veh.sim_time > 0.5, 3)
        assert gcs.command(176, 1, 4) == 0 and gcs.command(400, 1) == 0 and gcs.command(300) == 0
        assert ap.wait_for(lambda veh: not veh.armed and veh.landed, 10)  # landed, disarmed
        assert [s for s, _ in ap.reached_log] == [1, 2]  # no MISSION_ITEM_REACHED for the LAND
        gcs.close()
