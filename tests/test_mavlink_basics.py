"""The pieces of the MAVLink layer that need no vehicle: connection strings, the clocks,
signing keys, the tlog format, flavours and the item comparison used by verification."""

from __future__ import annotations

import struct
import time

import pytest

from uavmon.errors import BadInput
from uavmon.mavlink.connstr import parse_connection
from uavmon.mavlink.deadline import Deadline, VehicleClock
from uavmon.mavlink.flavour import PX4, ArduPilot, FlightMode, flavour_for, px4_custom_mode
from uavmon.mavlink.mission_transfers import item_difference, list_difference
from uavmon.mavlink.signing import SigningKey, key_from_options, parse_key_hex, read_key_file
from uavmon.mavlink.tlog import TlogWriter
from uavmon.mavlink.wire import mavlink, mavutil
from uavmon.mission.items import MissionItem


@pytest.mark.parametrize("text, device, listens", [
    ("udpin:0.0.0.0:14550", "udpin:0.0.0.0:14550", True),
    ("udpout:127.0.0.1:14550", "udpout:127.0.0.1:14550", False),
    ("udp:localhost:14550", "udp:localhost:14550", True),
    ("tcp:127.0.0.1:5760", "tcp:127.0.0.1:5760", False),
    ("tcpin:0.0.0.0:5760", "tcpin:0.0.0.0:5760", True),
    ("udpin:127.0.0.1:0", "udpin:127.0.0.1:0", True),
    ("/dev/ttyUSB0,57600", "/dev/ttyUSB0", False),
    ("COM3", "COM3", False),
])
def test_accepted_connection_strings(text, device, listens):
    spec = parse_connection(text)
    assert spec.pymavlink_device == device
    assert spec.listens is listens


def test_serial_baud_defaults_and_parses():
    assert parse_connection("/dev/ttyACM0").baud == 57600
    assert parse_connection("/dev/ttyUSB0,921600").baud == 921600


def test_a_link_to_a_terminal_device_outside_dev_is_a_serial_port_and_a_plain_file_is_not(tmp_path):
    # socat's `pty,link=/tmp/ttyV0` and a user's own links name serial ports outside /dev.
    radio, log = tmp_path / "ttyV0", tmp_path / "flight.tlog"
    radio.symlink_to("/dev/null")  # a character device
    log.write_bytes(b"")
    spec = parse_connection(f"{radio},115200")
    assert (spec.scheme, spec.device, spec.baud) == ("serial", str(radio), 115200)
    with pytest.raises(BadInput, match="not a network address or a serial device"):
        parse_connection(str(log))


@pytest.mark.parametrize("text, why", [
    ("udpin:14550", "missing host before port 14550 (e.g. udpin:0.0.0.0:14550)"),
    ("udpin:0.0.0.0:port", "is not a number"),
    ("udpout:127.0.0.1:70000", "out of range"),
    ("udpout:127.0.0.1:0", "out of range"),
    ("tcp:127.0.0.1", "missing ':PORT'"),
    ("udp://:14540", "MAVSDK's URL form"),
    ("udpin://0.0.0.0:14550", "pymavlink spells it 'udpin:0.0.0.0:14550'"),
    ("127.0.0.1:14550", "no scheme"),
    ("flight.tlog", "not a network address or a serial device"),
    ("serial:/dev/ttyUSB0", "unknown scheme"),
    ("/dev/ttyUSB0,fast", "baud rate 'fast'"),
    ("udpin:bad host:1", "invalid host"),
    ("", "empty"),
])
def test_malformed_connection_strings_name_the_string(text, why):
    with pytest.raises(BadInput) as err:
        parse_connection(text)
    message = str(err.value)
    assert "\n" not in message
    assert f"bad connection string {text!r}" in message
    assert why in message


def test_vehicle_clock_is_monotonic_and_counts_reboots():
    clock = VehicleClock()
    clock.update(10_000)
    clock.update(12_500)
    clock.update(12_400)  # out of order by a little: ignored
    assert clock.now_s() == pytest.approx(2.5)
    clock.update(300)  # a reboot: time keeps counting on from 2.5
    assert clock.reboots == 1
    clock.update(1300)
    assert clock.now_s() == pytest.approx(3.5)
    assert clock.time_boot_ms == 1300


def test_at_a_high_speedup_a_few_milliseconds_out_of_order_is_no_reboot():
    clock = VehicleClock()
    clock.update(1_000)
    time.sleep(0.4)
    clock.update(1_000 + 200_000)  # 200 vehicle seconds in 0.4 s or a little more: about 500x
    clock.update(1_000 + 200_000 - 3_400)  # 3.4 s back: 7 ms of wall time at 500x, reordering
    assert clock.reboots == 0
    clock.update(800)  # back to the start: a reboot
    assert clock.reboots == 1


def test_vehicle_time_deadline_needs_the_wall_floor_and_falls_back_to_wall_time():
    clock = VehicleClock()
    clock.update(0)
    fast = Deadline(5.0, clock, wall_floor_s=0.15)
    clock.update(10_000)  # ten vehicle seconds at once (a sped-up vehicle)
    assert not fast.expired()  # the wall floor has not passed yet
    time.sleep(0.17)
    assert fast.expired()
    dead = Deadline(0.2, clock)  # the vehicle's clock never moves again
    assert not dead.expired()
    time.sleep(0.22)
    assert dead.expired()  # wall-clock fallback
    assert "s" in dead.describe()


def test_wall_deadline_ignores_the_vehicle_clock():
    clock = VehicleClock()
    clock.update(0)
    protocol = Deadline(0.3)
    clock.update(100_000)
    assert not protocol.expired()


def test_signing_keys_never_echo_the_secret(tmp_path):
    secret = "ab" * 32
    key = parse_key_hex(secret)
    assert key.secret == bytes.fromhex(secret)
    assert secret not in repr(key) and secret not in str(key)
    with pytest.raises(BadInput) as err:
        parse_key_hex("c0ffee")
    assert "expected 64 hex digits" in str(err.value) and "c0ffee" not in str(err.value)
    with pytest.raises(BadInput) as err:
        parse_key_hex("zz" + "ab" * 31)
    assert "position 1" in str(err.value) and "zz" not in str(err.value)
    hex_file = tmp_path / "key.hex"
    hex_file.write_text(secret + "\n")
    assert read_key_file(hex_file).secret == key.secret
    raw_file = tmp_path / "key.bin"
    raw_file.write_bytes(bytes(range(32)))
    assert read_key_file(raw_file).secret == bytes(range(32))
    (tmp_path / "short").write_bytes(b"12345")
    with pytest.raises(BadInput, match="neither 64 hex digits on its first line nor 32 raw bytes"):
        read_key_file(tmp_path / "short")
    with pytest.raises(BadInput, match="give one, not both"):
        key_from_options(secret, str(hex_file))
    assert isinstance(key_from_options(None, str(hex_file)), SigningKey)
    assert key_from_options(None, None) is None


def test_tlog_records_read_back_with_pymavlink(tmp_path):
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    frames = [mav.heartbeat_encode(6, 8, 0, 0, 4).pack(mav),
              mav.mission_count_encode(1, 1, 3, 0).pack(mav)]
    path = tmp_path / "session.tlog"
    with TlogWriter(path) as tlog:
        for frame in frames:
            tlog.record(bytes(frame), when_s=1_700_000_000.25)
    data = path.read_bytes()
    assert struct.unpack(">Q", data[:8])[0] == 1_700_000_000_250_000
    log = mavutil.mavlink_connection(str(path))
    types = []
    while (msg := log.recv_match()) is not None:
        types.append(msg.get_type())
    assert types == ["HEARTBEAT", "MISSION_COUNT"]


def test_flavours_from_heartbeat_and_mode_numbers():
    copter = flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
    assert isinstance(copter, ArduPilot) and copter.home_offset(0) == 1 and copter.home_offset(1) == 0
    assert [copter.custom_mode_value(m) for m in (FlightMode.GUIDED, FlightMode.MISSION,
            FlightMode.RTL, FlightMode.LAND, FlightMode.HOLD)] == [4, 3, 6, 9, 5]
    assert copter.mode_of(3) is FlightMode.MISSION and copter.mode_name(16) == "POSHOLD"
    plane = flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_FIXED_WING)
    assert plane.custom_mode_value(FlightMode.MISSION) == 10
    px4 = flavour_for(mavlink.MAV_AUTOPILOT_PX4, mavlink.MAV_TYPE_QUADROTOR)
    assert isinstance(px4, PX4) and px4.home_offset(0) == 0 and not px4.partial_writes
    mission = px4_custom_mode(4, 4)
    assert px4.custom_mode_value(FlightMode.MISSION) == mission == 0x04040000
    assert px4.mode_of(mission) is FlightMode.MISSION and px4.mode_name(mission) == "AUTO.MISSION"
    assert px4.mode_name(px4_custom_mode(3)) == "POSCTL" and px4.mode_of(px4_custom_mode(3)) is None
    assert px4.set_mode_params(FlightMode.RTL) == (1.0, 4.0, 5.0)


def test_item_comparison_treats_equivalent_frames_and_float32_as_equal():
    sent = MissionItem(0, 6, 16, param1=0.1, x=123, y=456, z=100.0, current=1)
    assert item_difference(sent, MissionItem(0, 3, 16, param1=0.1, x=123, y=456, z=100.0)) is None
    assert item_difference(sent, MissionItem(0, 6, 16, param1=struct.unpack("<f", struct.pack(
        "<f", 0.1))[0], x=123, y=456, z=100.0)) is None
    assert item_difference(sent, MissionItem(0, 6, 16, param1=0.1, x=124, y=456, z=100.0)) == \
        "x: sent 123, vehicle has 124"
    assert list_difference([sent], []) == (0, "count: sent 1 items, vehicle has 0")
