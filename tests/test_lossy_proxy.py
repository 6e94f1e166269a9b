"""The lossy UDP proxy itself: seeded fates, counters, delay, reordering, cut/mend, retarget, CLI."""

from __future__ import annotations

import itertools
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sitl_mock.link_faults import FaultModel, Faults, parse_faults
from sitl_mock.lossy_proxy import REVERSE, LossyProxy, nth_message
from uavmon.errors import BadInput
from uavmon.mavlink.wire import mavlink

pytestmark = pytest.mark.timeout(30)
REPO_ROOT = Path(__file__).resolve().parents[1]


class Endpoint:
    """A plain UDP socket on loopback: one side of the relayed link."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)  # read after the burst
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def collect(self, quiet_s: float = 0.3) -> list[bytes]:
        """Everything that arrives until the line stays quiet for `quiet_s`."""
        got: list[bytes] = []
        last = time.monotonic()
        while time.monotonic() - last < quiet_s:
            try:
                data, _ = self.sock.recvfrom(65535)
            except TimeoutError:
                continue
            got.append(data)
            last = time.monotonic()
        return got

    def close(self) -> None:
        self.sock.close()


def relay(faults: Faults, seed: int, count: int = 200) -> list[bytes]:
    """Send `count` numbered datagrams through a proxy; what reached the far side, in order."""
    vehicle, gcs = Endpoint(), Endpoint()
    try:
        with LossyProxy(vehicle.address, forward=faults, seed=seed) as proxy:
            for i in range(count):
                gcs.sock.sendto(b"%05d" % i, proxy.address)
                time.sleep(0.0005)
            got = vehicle.collect()
            stats = proxy.stats()["forward"]
        assert stats["received"] == count
        assert stats["sent"] == len(got) == count - stats["dropped"] + stats["duplicated"]
        return got
    finally:
        vehicle.close()
        gcs.close()


def test_fates_are_seeded_and_independent_of_what_happened_before():
    faults = Faults(loss=0.2, duplicate=0.1, reorder=0.1, delay=0.01, jitter=0.005)
    first = FaultModel(faults, 7, 0)
    fates = [first.fate() for _ in range(2000)]
    again = FaultModel(faults, 7, 0)
    assert [again.fate() for _ in range(2000)] == fates
    other = FaultModel(faults, 8, 0)
    assert [other.fate() for _ in range(2000)] != fates
    reverse = FaultModel(faults, 7, 1)
    assert [reverse.fate() for _ in range(2000)] != fates  # each direction has its own stream
    dropped = sum(f.dropped for f in fates) / len(fates)
    duplicated = sum(len(f.delays) == 2 for f in fates) / len(fates)
    assert 0.17 < dropped < 0.23 and 0.06 < duplicated < 0.10  # 10 % of the 80 % kept
    delays = [d for f in fates for d in f.delays if not f.reordered]
    assert min(delays) >= 0.005 and max(delays) <= 0.015
    held = [f.delays[0] for f in fates if f.reordered and f.delays]
    assert held and min(held) >= 0.005 + faults.hold


@pytest.mark.slow
def test_the_same_seed_loses_the_same_datagrams():
    faults = Faults(loss=0.3)
    first = relay(faults, seed=3)
    assert relay(faults, seed=3) == first
    assert relay(faults, seed=4) != first
    assert 0.2 * 200 < 200 - len(first) < 0.4 * 200
    assert first == sorted(first)  # loss alone never reorders


def test_delay_duplicates_and_reordering():
    got = relay(Faults(duplicate=0.2, reorder=0.2, hold=0.02), seed=1)
    numbers = [int(d) for d in got]
    assert len(numbers) > 200 and sorted(set(numbers)) == list(range(200))
    overtaken = sum(1 for a, b in itertools.pairwise(numbers) if b < a)
    assert overtaken >= 15
    vehicle, gcs = Endpoint(), Endpoint()
    with LossyProxy(vehicle.address, forward=Faults(delay=0.15)) as proxy:
        start = time.monotonic()
        gcs.sock.sendto(b"late", proxy.address)
        vehicle.sock.settimeout(2)
        data, _ = vehicle.sock.recvfrom(100)
        assert data == b"late" and time.monotonic() - start >= 0.15
    vehicle.close()
    gcs.close()


def test_replies_go_back_to_each_sender_and_cut_mend_retarget():
    vehicle, gcs_a, gcs_b = Endpoint(), Endpoint(), Endpoint()
    with LossyProxy(vehicle.address) as proxy:
        gcs_a.sock.sendto(b"from a", proxy.address)
        gcs_b.sock.sendto(b"from b", proxy.address)
        seen = {}
        for _ in range(2):
            data, upstream = vehicle.sock.recvfrom(100)
            seen[data] = upstream
        assert seen[b"from a"] != seen[b"from b"]  # one upstream socket per ground station
        vehicle.sock.sendto(b"to a", seen[b"from a"])
        vehicle.sock.sendto(b"to b", seen[b"from b"])
        assert gcs_a.sock.recvfrom(100)[0] == b"to a" and gcs_b.sock.recvfrom(100)[0] == b"to b"
        proxy.cut()
        gcs_a.sock.sendto(b"lost", proxy.address)
        assert vehicle.collect(0.2) == []
        proxy.mend()
        restarted = Endpoint()
        proxy.retarget(restarted.address)
        gcs_a.sock.sendto(b"again", proxy.address)
        assert restarted.sock.recvfrom(100)[0] == b"again"
        stats = proxy.stats()
        assert stats["forward"]["cut"] == 1 and stats["forward"]["received"] == 4
        assert stats["reverse"]["sent"] == 2
        restarted.close()
    for end in (vehicle, gcs_a, gcs_b):
        end.close()


def test_fault_specs_and_their_errors():
    assert parse_faults("loss=10%,delay=20ms,jitter=0.005s,duplicate=0.01") == \
        Faults(loss=0.1, duplicate=0.01, delay=0.02, jitter=0.005)
    for spec, message in [("loss=2", "within 0..1"), ("lose=0.1", "NAME=VALUE"),
                          ("delay=fast", "expected a time"), ("jitter=11s", "within 0..10 s"),
                          ("loss", "NAME=VALUE")]:
        with pytest.raises(BadInput, match=message):
            parse_faults(spec, "--forward")


@pytest.mark.slow
def test_cli_relays_and_prints_its_counters_on_sigterm():
    vehicle, gcs = Endpoint(), Endpoint()
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "sitl_mock.lossy_proxy", "--listen", "127.0.0.1:0",
                             "--to", f"127.0.0.1:{vehicle.address[1]}", "--loss", "0.5", "--seed", "2",
                             "--reverse", "loss=0"], cwd=REPO_ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        banner = proc.stdout.readline()
        assert "forward: loss 50 %; reverse: clean; seed 2" in banner
        port = int(banner.split("relaying udp 127.0.0.1:")[1].split()[0])
        for i in range(40):
            gcs.sock.sendto(b"%d" % i, ("127.0.0.1", port))
        got = vehicle.collect()
        assert 8 < len(got) < 32
    finally:
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
        vehicle.close()
        gcs.close()
    assert proc.returncode == 0, err
    sent_bytes = sum(len(b"%d" % i) for i in range(40))
    assert f"forward: received 40, bytes {sent_bytes}, dropped {40 - len(got)}" in out


def mission_ack_frame(codec) -> bytes:
    return codec.mission_ack_encode(255, 190, 0, 0).pack(codec)


def test_cut_at_the_nth_message_drops_it_and_everything_after_until_mended():
    vehicle, gcs = Endpoint(), Endpoint()
    codec = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    heartbeat = codec.heartbeat_encode(2, 12, 0, 0, 0).pack(codec)
    with LossyProxy(vehicle.address) as proxy:
        proxy.cut_at(REVERSE, nth_message("MISSION_ACK", 2))
        gcs.sock.sendto(b"hello", proxy.address)  # the vehicle learns where to answer
        _, upstream = vehicle.sock.recvfrom(100)
        sent = [heartbeat, b"not mavlink", mission_ack_frame(codec), heartbeat, mission_ack_frame(codec),
                heartbeat]
        for data in sent:
            vehicle.sock.sendto(data, upstream)
            time.sleep(0.01)
        got = gcs.collect(0.3)
        assert got == sent[:4] and proxy.wait_cut(0)  # the second ACK and what follows are lost
        proxy.mend()
        vehicle.sock.sendto(heartbeat, upstream)
        assert gcs.collect(0.3) == [heartbeat] and not proxy.is_cut  # a cut_at fires once
        assert proxy.stats()["reverse"]["cut"] == 2
    for end in (vehicle, gcs):
        end.close()


@pytest.mark.slow
def test_cli_cuts_at_a_message_and_mends_after_cut_for():
    vehicle, gcs = Endpoint(), Endpoint()
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "sitl_mock.lossy_proxy", "--listen", "127.0.0.1:0",
                             "--to", f"127.0.0.1:{vehicle.address[1]}", "--cut-at", "reverse:mission_ack:1",
                             "--cut-for", "300ms"], cwd=REPO_ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    codec = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    try:
        port = int(proc.stdout.readline().split("relaying udp 127.0.0.1:")[1].split()[0])
        gcs.sock.sendto(b"hello", ("127.0.0.1", port))
        _, upstream = vehicle.sock.recvfrom(100)
        vehicle.sock.sendto(mission_ack_frame(codec), upstream)
        assert proc.stdout.readline().strip().endswith(": cut at MISSION_ACK number 1 (reverse)")
        assert proc.stdout.readline().strip().endswith(": mended after 0.3 s")
        vehicle.sock.sendto(b"after", upstream)
        assert gcs.collect(0.3) == [b"after"]
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=10)
        vehicle.close()
        gcs.close()
    assert proc.returncode == 0


@pytest.mark.parametrize("args, message", [
    (["--cut-at", "sideways:MISSION_ACK:1"], "direction must be forward or reverse"),
    (["--cut-at", "reverse:NO_SUCH_THING:1"], "is not a MAVLink message name"),
    (["--cut-at", "reverse:MISSION_ACK:0"], "outside 1..1000000"),
    (["--cut-at", "reverse:MISSION_ACK"], "expected DIRECTION:MESSAGE:N"),
    (["--cut-for", "5s"], "--cut-for: only with --cut-at"),
])
def test_cli_cut_errors_are_one_line_and_exit_2(args, message, capsys):
    from sitl_mock.lossy_proxy import main
    assert main(["--listen", "127.0.0.1:0", "--to", "127.0.0.1:9", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
