"""A lossy UDP relay between ground stations and a vehicle, for tests and demos.

    python -m sitl_mock.lossy_proxy --listen 127.0.0.1:14550 --to 127.0.0.1:14540 --loss 0.1
    python -m sitl_mock.lossy_proxy --listen 127.0.0.1:0 --to 127.0.0.1:5762 \
        --forward loss=0.2,delay=30ms,jitter=10ms --reverse loss=5%,duplicate=1% --seed 7
    python -m sitl_mock.lossy_proxy --to 127.0.0.1:14540 --cut-at reverse:MISSION_ACK:8 --cut-for 5s

It receives datagrams on `--listen` and relays them to `--to`; what `--to` answers goes back
to the sender. *Forward* is the direction listen → to, *reverse* the way back: with a ground
station that sends to the proxy and a vehicle listening at `--to` (`udpin`), forward is the
uplink. Each peer of the listen side gets its own upstream socket (as a NAT would), so a
vehicle that keeps one codec per peer sees the ground stations apart.

Every datagram meets a seeded fate (`sitl_mock.link_faults`): dropped, duplicated, delayed
with jitter, held back so that later ones overtake it. A datagram may carry several MAVLink
frames, as a telemetry radio's air packet does; they share its fate. `cut()` drops everything
until `mend()` (a link that dies), `cut_at()` cuts at the first datagram a test picks (a
radio that dies just as the vehicle answers), `retarget()` points the relay at a restarted
vehicle.
Counters per direction are in `stats()`; the CLI prints them when it stops.
"""

from __future__ import annotations

import argparse
import contextlib
import heapq
import itertools
import select
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

from sitl_mock.link_faults import FaultModel, Faults, parse_duration, parse_faults, parse_rate
from uavmon.errors import BadInput, UavmonError
from uavmon.mavlink.wire import mavlink
from uavmon.oneline_parser import OneLineParser

PROG = "sitl_mock.lossy_proxy"
MAX_PEERS = 64
MAX_DATAGRAM = 65535
FORWARD, REVERSE = "forward", "reverse"


@dataclass
class DirectionStats:
    """What happened to the datagrams of one direction (copies sent include duplicates)."""

    received: int = 0
    bytes: int = 0
    dropped: int = 0
    cut: int = 0
    duplicated: int = 0
    reordered: int = 0
    delayed: int = 0
    sent: int = 0


def parse_address(text: str, option: str, *, allow_port_zero: bool) -> tuple[str, int]:
    """`HOST:PORT` (a `udp:`/`udpin:`/`udpout:` prefix is tolerated) -> (host, port)."""
    raw = text.strip()
    for prefix in ("udpin:", "udpout:", "udp:"):
        if raw.startswith(prefix):
            raw = raw[len(prefix):]
            break
    host, sep, port_text = raw.rpartition(":")
    if not sep or not host:
        raise BadInput(f"{option}: expected HOST:PORT, got {text!r}")
    try:
        port = int(port_text)
    except ValueError:
        raise BadInput(f"{option}: port must be an integer, got {port_text!r} in {text!r}") from None
    low = 0 if allow_port_zero else 1
    if not low <= port <= 65535:
        raise BadInput(f"{option}: port {port} is outside {low}..65535 in {text!r}")
    try:
        resolved = socket.gethostbyname(host)
    except OSError:
        raise BadInput(f"{option}: unknown host {host!r} in {text!r}") from None
    return resolved, port


def nth_message(message_type: str, n: int) -> Callable[[bytes], bool]:
    """A `cut_at` predicate: true at the datagram that carries the n-th `message_type`
    (e.g. the vehicle's 8th MISSION_ACK); what is not MAVLink is skipped."""
    codec = mavlink.MAVLink(None)
    codec.robust_parsing = True
    seen = 0

    def carries_it(data: bytes) -> bool:
        nonlocal seen
        seen += sum(m.get_type() == message_type for m in codec.parse_buffer(data) or [])
        return seen >= n
    return carries_it


def _as_address(value: str | tuple[str, int], option: str, allow_port_zero: bool) -> tuple[str, int]:
    if isinstance(value, str):
        return parse_address(value, option, allow_port_zero=allow_port_zero)
    return value


class LossyProxy:
    """A seeded, fault-injecting UDP relay (see the module docstring). Use as a context manager."""

    def __init__(self, to: str | tuple[str, int], *, listen: str | tuple[str, int] = "127.0.0.1:0",
                 forward: Faults | None = None, reverse: Faults | None = None, seed: int = 0) -> None:
        self.target = _as_address(to, "--to", allow_port_zero=False)
        listen_at = _as_address(listen, "--listen", allow_port_zero=True)
        self.seed = seed
        self._models = {FORWARD: FaultModel(forward or Faults(), seed, 0),
                        REVERSE: FaultModel(reverse or Faults(), seed, 1)}
        self._stats = {FORWARD: DirectionStats(), REVERSE: DirectionStats()}
        self._lock = threading.Lock()
        self._cut = threading.Event()  # set: every datagram is dropped
        self._cut_when: dict[str, Callable[[bytes], bool]] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._queue: list[tuple[float, int, socket.socket, tuple[str, int], bytes]] = []
        self._order = itertools.count()
        self._upstream: dict[tuple[str, int], socket.socket] = {}  # listen-side peer -> its socket
        self._peer_of: dict[socket.socket, tuple[str, int]] = {}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind(listen_at)
        except OSError as exc:
            self.sock.close()
            raise BadInput(f"--listen {listen_at[0]}:{listen_at[1]}: cannot bind: "
                           f"{exc.strerror or exc}") from None
        self.sock.setblocking(False)

    # ---- control ----------------------------------------------------------------------

    @property
    def address(self) -> tuple[str, int]:
        host, port = self.sock.getsockname()[:2]
        return host, port

    @property
    def port(self) -> int:
        return self.address[1]

    def faults(self, direction: str) -> Faults:
        return self._models[direction].faults

    def set_faults(self, *, forward: Faults | None = None, reverse: Faults | None = None) -> None:
        """Change the fault rates while running (the random streams carry on)."""
        with self._lock:
            if forward is not None:
                self._models[FORWARD].faults = forward
            if reverse is not None:
                self._models[REVERSE].faults = reverse

    def cut(self) -> None:
        """Drop every datagram both ways, and those in flight, until `mend()`."""
        with self._lock:
            self._cut.set()
            self._queue.clear()

    def cut_at(self, direction: str, predicate: Callable[[bytes], bool]) -> None:
        """`cut()` at the first datagram of `direction` for which `predicate` holds (that one
        dropped too); `predicate` sees every datagram of it until then, in order."""
        with self._lock:
            self._cut_when[direction] = predicate

    @property
    def is_cut(self) -> bool:
        return self._cut.is_set()

    def wait_cut(self, timeout_s: float) -> bool:
        """Wait until the link is cut (by `cut()` or a `cut_at` datagram); False on the timeout."""
        return self._cut.wait(timeout_s)

    def mend(self) -> None:
        with self._lock:
            self._cut.clear()

    def retarget(self, to: str | tuple[str, int]) -> None:
        """Relay to another vehicle address from now on (a vehicle restarted elsewhere)."""
        address = _as_address(to, "--to", allow_port_zero=False)
        with self._lock:
            self.target = address

    def stats(self) -> dict[str, dict[str, int]]:
        with self._lock:
            return {name: asdict(s) for name, s in self._stats.items()}

    # ---- lifetime ---------------------------------------------------------------------

    def start(self) -> LossyProxy:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="lossy-proxy", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        for sock in [self.sock, *self._upstream.values()]:
            with contextlib.suppress(OSError):
                sock.close()

    def __enter__(self) -> LossyProxy:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ---- the relay --------------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop.is_set():
            with self._lock:
                due = self._queue[0][0] if self._queue else None
                readers = [self.sock, *self._upstream.values()]
            timeout = 0.05 if due is None else min(0.05, max(0.0, due - time.monotonic()))
            try:
                readable, _, _ = select.select(readers, [], [], timeout)
            except (OSError, ValueError):
                if self._stop.is_set():
                    return
                continue
            for sock in readable:
                self._drain(sock)
            self._send_due()

    def _drain(self, sock: socket.socket) -> None:
        for _ in range(256):
            try:
                data, source = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return  # e.g. ICMP port unreachable from a vehicle that is not up yet
            if sock is self.sock:
                upstream = self._upstream_for(source[:2])
                if upstream is not None:
                    with self._lock:
                        target = self.target
                    self._relay(FORWARD, upstream, target, data)
            else:
                self._relay(REVERSE, self.sock, self._peer_of[sock], data)

    def _upstream_for(self, peer: tuple[str, int]) -> socket.socket | None:
        sock = self._upstream.get(peer)
        if sock is None:
            if len(self._upstream) >= MAX_PEERS:
                return None
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1" if self.target[0].startswith("127.") else "0.0.0.0", 0))
            sock.setblocking(False)
            with self._lock:
                self._upstream[peer] = sock
            self._peer_of[sock] = peer
        return sock

    def _relay(self, direction: str, out: socket.socket, to: tuple[str, int], data: bytes) -> None:
        now = time.monotonic()
        with self._lock:
            stats = self._stats[direction]
            stats.received += 1
            stats.bytes += len(data)
            fate = self._models[direction].fate()  # drawn even when cut: fates stay aligned
            when = self._cut_when.get(direction)
            if when is not None and not self._cut.is_set() and when(data):
                del self._cut_when[direction]
                self._cut.set()
                self._queue.clear()
            if self._cut.is_set():
                stats.cut += 1
                return
            if fate.dropped:
                stats.dropped += 1
                return
            stats.duplicated += len(fate.delays) > 1
            stats.reordered += fate.reordered
            for delay in fate.delays:
                stats.delayed += delay > 0
                heapq.heappush(self._queue, (now + delay, next(self._order), out, to, data))

    def _send_due(self) -> None:
        now = time.monotonic()
        while True:
            with self._lock:
                if not self._queue or self._queue[0][0] > now:
                    return
                _, _, out, to, data = heapq.heappop(self._queue)
                direction = REVERSE if out is self.sock else FORWARD
                self._stats[direction].sent += 1
            with contextlib.suppress(OSError):
                out.sendto(data, to)


# ---- command line ---------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog=PROG,
                       description="Relay UDP between ground stations and a vehicle, dropping, "
                                   "duplicating, delaying and reordering datagrams (seeded).")
    p.add_argument("--listen", default="127.0.0.1:14550", metavar="HOST:PORT",
                   help="where ground stations (or the vehicle) send to (default %(default)s; port 0: any)")
    p.add_argument("--to", required=True, metavar="HOST:PORT", help="where to relay (the other side)")
    p.add_argument("--loss", default="0", metavar="RATE", help="drop rate both ways (0.1 or 10%%)")
    p.add_argument("--duplicate", default="0", metavar="RATE", help="duplication rate both ways")
    p.add_argument("--reorder", default="0", metavar="RATE", help="rate of datagrams held back both ways")
    p.add_argument("--delay", default="0", metavar="TIME", help="one-way delay both ways (20ms, 0.02s)")
    p.add_argument("--jitter", default="0", metavar="TIME", help="± uniform jitter on the delay")
    p.add_argument("--forward", default="", metavar="SPEC",
                   help="listen→to faults over the above, e.g. loss=0.2,delay=30ms,jitter=5ms,hold=30ms")
    p.add_argument("--reverse", default="", metavar="SPEC", help="to→listen faults, same form")
    p.add_argument("--seed", default="0", metavar="N", help="random seed (same seed, same fates)")
    p.add_argument("--cut-at", default=None, metavar="DIRECTION:MESSAGE:N",
                   help="cut the link at the datagram carrying the N-th MESSAGE of DIRECTION (forward or "
                        "reverse), e.g. reverse:MISSION_ACK:8: a radio dying just as the vehicle answers")
    p.add_argument("--cut-for", default=None, metavar="TIME",
                   help="mend a --cut-at cut after TIME (5s, 500ms; default: cut until stopped)")
    p.add_argument("--stats-every", default="0", metavar="S",
                   help="print the counters every S seconds (default: only when stopping)")
    return p


def faults_from(args: argparse.Namespace) -> tuple[Faults, Faults]:
    both = Faults(loss=parse_rate(args.loss, "--loss"), duplicate=parse_rate(args.duplicate, "--duplicate"),
                  reorder=parse_rate(args.reorder, "--reorder"), delay=parse_duration(args.delay, "--delay"),
                  jitter=parse_duration(args.jitter, "--jitter"))
    return (parse_faults(args.forward, "--forward", both), parse_faults(args.reverse, "--reverse", both))


def parse_cut_at(text: str) -> tuple[str, str, int]:
    """`reverse:MISSION_ACK:8` -> (direction, message type, n)."""
    parts = text.strip().split(":")
    if len(parts) != 3:
        raise BadInput(f"--cut-at: expected DIRECTION:MESSAGE:N such as reverse:MISSION_ACK:8, got {text!r}")
    direction, message, count = parts[0].lower(), parts[1].upper(), parts[2]
    if direction not in (FORWARD, REVERSE):
        raise BadInput(f"--cut-at: direction must be forward or reverse, got {parts[0]!r} in {text!r}")
    if not hasattr(mavlink, f"MAVLink_{message.lower()}_message"):
        raise BadInput(f"--cut-at: {parts[1]!r} is not a MAVLink message name (e.g. MISSION_ACK) in {text!r}")
    return direction, message, _whole(count, "--cut-at", 1, 1_000_000)


def _whole(text: str, option: str, low: int, high: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise BadInput(f"{option}: expected a whole number, got {text!r}") from None
    if not low <= value <= high:
        raise BadInput(f"{option}: {value} is outside {low}..{high}")
    return value


def format_stats(stats: dict[str, dict[str, int]]) -> str:
    return "; ".join(f"{name}: " + ", ".join(f"{k} {v}" for k, v in counts.items())
                     for name, counts in stats.items())


def _cut_then_mend(proxy: LossyProxy, what: str, cut_for: float | None, stop: threading.Event) -> None:
    """Say when a `--cut-at` cut happens, and mend it after `--cut-for` (a thread of the CLI)."""
    while not proxy.wait_cut(0.5):
        if stop.is_set():
            return
    print(f"{PROG}: cut at {what}", flush=True)
    if cut_for is None or stop.wait(cut_for):
        return
    proxy.mend()
    print(f"{PROG}: mended after {cut_for:g} s", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        forward, reverse = faults_from(args)
        seed = _whole(args.seed, "--seed", 0, 2**31 - 1)
        every = _whole(args.stats_every, "--stats-every", 0, 86400)
        cut_at = None if args.cut_at is None else parse_cut_at(args.cut_at)
        cut_for = None if args.cut_for is None else parse_duration(args.cut_for, "--cut-for")
        if cut_for is not None and cut_at is None:
            raise BadInput("--cut-for: only with --cut-at")
        proxy = LossyProxy(args.to, listen=args.listen, forward=forward, reverse=reverse, seed=seed)
    except UavmonError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return exc.exit_status
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    if cut_at is not None:  # armed before the port is announced: the first datagram may be the one
        direction, message, n = cut_at
        proxy.cut_at(direction, nth_message(message, n))
        threading.Thread(target=_cut_then_mend, args=(proxy, f"{message} number {n} ({direction})",
                                                      cut_for, stop), daemon=True).start()
    with proxy:
        host, port = proxy.address
        print(f"{PROG}: relaying udp {host}:{port} <-> {proxy.target[0]}:{proxy.target[1]} "
              f"(forward: {forward.describe()}; reverse: {reverse.describe()}; seed {seed})", flush=True)
        while not stop.wait(every or 0.5):
            if every:
                print(f"{PROG}: {format_stats(proxy.stats())}", flush=True)
    print(f"{PROG}: {format_stats(proxy.stats())}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
