"""Signing on the vehicle side, and a vehicle that survives whatever arrives on its links."""

from __future__ import annotations

import random
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sitl_mock import MockVehicle, Timing
from sitl_mock.raw_gcs import RawGcs, waypoints
from uavmon.mavlink.wire import mavlink

REPO_ROOT = Path(__file__).resolve().parents[1]
KEY = bytes(range(32))
WRONG_KEY = bytes(range(1, 33))
pytestmark = pytest.mark.timeout(40)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.slow
def test_signing_accepts_the_keyed_gcs_and_rejects_the_others(flavour: str) -> None:
    with MockVehicle(autopilot=flavour, speedup=20, signing_key=KEY, prearm_s=0.5) as v:
        good = RawGcs(v.port(), key=KEY)
        unsigned = RawGcs(v.port(), sysid=201)
        wrong = RawGcs(v.port(), sysid=202, key=WRONG_KEY)
        items = waypoints(v.home, 4, with_home=flavour == "ardupilot")
        v.wait_for(lambda veh: veh.sim_time > 1.0, 3.0)

        for stranger, how in ((unsigned, "unsigned"), (wrong, "badly signed")):
            stranger.drain()  # it was not reading: its socket buffer is full of telemetry
            stranger.statustexts.clear()
            assert stranger.upload(items, timeout=0.6) is None  # MISSION_COUNT dropped: no answer
            assert stranger.command(400, 1, timeout=0.3) is None  # no ACK for an unsigned arm
            assert not v.armed and len(v.mission_items()) == (1 if flavour == "ardupilot" else 0)
            seen = stranger.texts(timeout=0.3)
            assert any(f"Rejected {how}" in t for t in seen), (how, seen, v.counters)
            hb = stranger.wait("HEARTBEAT")  # a stranger still sees the vehicle
            assert hb is not None and hb.get_signed() is False  # (it cannot check our signature)

        assert good.upload(items) == 0
        assert good.command(400, 1) == 0 and v.armed
        hb = good.wait("HEARTBEAT", where=lambda m: m.get_srcSystem() == 1)
        assert hb is not None and hb.get_signed()  # the vehicle signs what it sends
        assert v.counters["rejected_unsigned"] >= 4
        for gcs in (good, unsigned, wrong):
            gcs.close()


@pytest.mark.slow
def test_signing_key_never_printed(tmp_path: Path) -> None:
    key_file = tmp_path / "key.hex"
    key_file.write_text(KEY.hex() + "\n")
    env = {"PYTHONPATH": str(REPO_ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "sitl_mock", "--link", "udpin:127.0.0.1:0", "--verbose",
                             "--signing-key-file", str(key_file), "--speedup", "10"],
                            cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert "signing on" in line
        port = int(line.split("udpin:127.0.0.1:")[1].split(" ")[0])
        stranger = RawGcs(port)
        stranger.command(400, 1, timeout=0.5)
        assert any("Rejected unsigned" in t for t in stranger.texts(timeout=1.5))
        stranger.close()
    finally:
        proc.terminate()
        out, err = proc.communicate(timeout=10)
    assert "Rejected unsigned COMMAND_LONG" in err
    for text in (line, out, err):
        assert KEY.hex() not in text.lower() and KEY.hex().upper() not in text


def _random_message(rng: random.Random) -> mavlink.MAVLink_message:
    """A well-formed frame with hostile values: NaN, inf, huge counts, wild sequence numbers."""
    nasty = [float("nan"), float("inf"), -float("inf"), 1e38, -1.0, 0.0, 21196.0, 65535.0]

    def f() -> float:
        return rng.choice(nasty) if rng.random() < 0.5 else rng.uniform(-1e6, 1e6)

    def u16() -> int:
        return rng.choice([0, 1, 2, 649, 650, 651, 999, 1000, 1001, 65535, rng.randrange(65536)])

    def i32() -> int:
        return rng.randrange(-2**31, 2**31)

    m = mavlink
    kind = rng.randrange(9)
    if kind == 0:
        command = rng.choice([20, 21, 22, 176, 178, 192, 193, 224, 300, 400, 410, 510, 511, 512, 520, u16()])
        return m.MAVLink_command_long_message(1, 1, command, 0, f(), f(), f(), f(), f(), f(), f())
    if kind == 1:
        command = rng.choice([176, 192, 400, u16()])
        return m.MAVLink_command_int_message(1, 1, rng.randrange(256), command, 0, 0, f(), f(), f(), f(),
                                             i32(), i32(), f())
    if kind == 2:
        return m.MAVLink_mission_count_message(1, 1, u16(), rng.choice([0, 1, 2, 3, 255]))
    if kind == 3:
        return m.MAVLink_mission_item_int_message(1, 1, u16(), rng.randrange(256), u16(), rng.randrange(256),
                                                  rng.randrange(256), f(), f(), f(), f(), i32(), i32(), f(),
                                                  rng.choice([0, 1, 2, 7]))
    if kind == 4:
        return m.MAVLink_mission_request_int_message(1, 1, u16(), rng.choice([0, 1, 2, 9]))
    if kind == 5:
        return m.MAVLink_mission_write_partial_list_message(1, 1, rng.randrange(-32768, 32768),
                                                            rng.randrange(-32768, 32768), rng.randrange(3))
    if kind == 6:
        return m.MAVLink_set_mode_message(1, rng.randrange(256), rng.randrange(2**32))
    if kind == 7:
        name = rng.choice([b"WPNAV_SPEED", b"MPC_XY_CRUISE", b"X" * 16])
        return m.MAVLink_param_set_message(1, 1, name, f(), rng.randrange(1, 11))
    return mavlink.MAVLink_request_data_stream_message(1, 1, rng.randrange(256), rng.randrange(65536),
                                                       rng.randrange(2))


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_fuzzed_link_never_stops_the_vehicle(flavour: str) -> None:
    rng = random.Random(4)
    timing = Timing(transfer_timeout_floor_s=0.5)
    with MockVehicle(autopilot=flavour, speedup=50, prearm_s=0.2, timing=timing) as v:
        gcs = RawGcs(v.port(), sysid=77)
        codec = mavlink.MAVLink(None, srcSystem=77, srcComponent=190)
        sock, address = gcs.conn.port, ("127.0.0.1", v.port())
        for i in range(2500):
            choice = i % 5
            if choice == 0:  # pure noise, sometimes starting with a frame marker
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
                if rng.random() < 0.5:
                    data = bytes([rng.choice([0xFE, 0xFD])]) + data
            else:
                frame = bytearray(_random_message(rng).pack(codec))
                if choice == 2:  # truncated
                    frame = frame[: rng.randrange(1, len(frame))]
                elif choice == 3:  # one corrupted byte (bad CRC, bad length or bad flags)
                    frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
                elif choice == 4 and rng.random() < 0.3:  # signed-looking flag with no signature
                    frame[2] |= 0x01
                data = bytes(frame)
            sock.sendto(data, address)
            if i % 250 == 0:
                time.sleep(0.01)
        assert v.loop_error is None
        assert v.counters["bad_frames"] > 100
        # still a vehicle: heartbeats, a clean mission upload, a download
        clean = RawGcs(v.port())
        assert clean.wait("HEARTBEAT", where=lambda m: m.get_srcSystem() == 1) is not None
        # a fuzzed MISSION_COUNT may have opened an upload: it times out like any stalled one
        assert v.wait_for(lambda veh: veh.protocol.upload is None, 5.0)
        items = waypoints(v.home, 5, with_home=flavour == "ardupilot")
        clean.drain()
        assert clean.upload(items, timeout=8) == 0
        back = clean.download()
        assert back is not None and [(m.x, m.y) for m in back] == [(i.x, i.y) for i in items]
        assert v.loop_error is None
        gcs.close()
        clean.close()


def test_garbage_on_a_tcp_link_drops_only_that_connection_state() -> None:
    import socket

    with MockVehicle(links=["tcpin:127.0.0.1:0"], autopilot="px4", speedup=20) as v:
        raw = socket.create_connection(("127.0.0.1", v.port()), timeout=2)
        raw.sendall(bytes([0xFD, 0xFF, 0x00]) + struct.pack("<I", 0xDEADBEEF) * 100)
        raw.close()
        conn = socket.create_connection(("127.0.0.1", v.port()), timeout=2)
        codec = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        conn.sendall(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(codec))
        deadline = time.monotonic() + 5
        seen = []
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        while time.monotonic() < deadline and not any(m.get_type() == "HEARTBEAT" for m in seen):
            seen.extend(parser.parse_buffer(conn.recv(4096)) or [])
        conn.close()
        assert any(m.get_type() == "HEARTBEAT" for m in seen)
        assert v.loop_error is None
