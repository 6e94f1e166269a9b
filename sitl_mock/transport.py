"""The sockets the vehicle serves: UDP and TCP links, each with its own peers and codecs.

A link is what an autopilot calls a channel (a telemetry radio, a USB port, a UDP port).
Every peer (a UDP source address, an accepted TCP connection) gets its own MAVLink codec, so
sequence numbers, partial frames and signing timestamps never mix between ground stations.
Replies go to the peer a request came from; streams and broadcasts go to every peer of a link.
Only the connection strings pymavlink users type are accepted: udpin, udp (= udpin), udpout,
tcpin, tcp.
"""

from __future__ import annotations

import contextlib
import errno
import socket
from collections.abc import Callable
from dataclasses import dataclass

from uavmon.errors import BadInput
from uavmon.mavlink.wire import mavlink

UDP_PEER_EXPIRY_S = 30.0  # a UDP ground station silent this long is forgotten
UDP_DATAGRAM_BYTES = 1400  # frames queued in one loop round share datagrams up to this size
TCP_RECONNECT_S = 1.0
MAX_TCP_BACKLOG_BYTES = 1 << 20
KINDS = ("udpin", "udp", "udpout", "tcpin", "tcp")


@dataclass(frozen=True)
class Endpoint:
    kind: str  # one of KINDS, "udp" normalised to "udpin"
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_connection(text: str) -> Endpoint:
    """`udpin:127.0.0.1:14550` and friends; port 0 asks for a free port (udpin/tcpin)."""
    parts = text.strip().split(":")
    if len(parts) != 3 or parts[0] not in KINDS:
        raise BadInput(f"--link: expected KIND:HOST:PORT with KIND one of {', '.join(KINDS)}, got {text!r}")
    kind, host, port_text = parts
    if not host:
        raise BadInput(f"--link: missing host in {text!r}")
    try:
        port = int(port_text)
    except ValueError:
        raise BadInput(f"--link: port must be an integer, got {port_text!r} in {text!r}") from None
    if not 0 <= port <= 65535:
        raise BadInput(f"--link: port {port} is outside 0..65535 in {text!r}")
    kind = "udpin" if kind == "udp" else kind
    if port == 0 and kind in ("udpout", "tcp"):
        raise BadInput(f"--link: {kind} needs the ground station's real port, got 0 in {text!r}")
    return Endpoint(kind, host, port)


CodecFactory = Callable[[], mavlink.MAVLink]


class Peer:
    """One ground station on a link: its address and its own codec."""

    def __init__(self, link: MockLink, address: object, codec: mavlink.MAVLink, now: float) -> None:
        self.link = link
        self.address = address
        self.codec = codec
        self.last_heard = now
        self.sock: socket.socket | None = None  # TCP peers own a socket
        self.backlog = bytearray()

    def __repr__(self) -> str:
        return f"Peer({self.link.endpoint}, {self.address})"


class MockLink:
    """Base: a set of peers behind one endpoint; subclasses do the socket work."""

    def __init__(self, endpoint: Endpoint, index: int, codec_factory: CodecFactory) -> None:
        self.endpoint = endpoint
        self.index = index
        self.codec_factory = codec_factory
        self.peers: list[Peer] = []
        self.errors = 0

    @property
    def address(self) -> tuple[str, int]:
        """Where it listens (or sends from), with the real port when 0 was asked."""
        raise NotImplementedError

    def read_sockets(self) -> list[socket.socket]:
        raise NotImplementedError

    def write_sockets(self) -> list[socket.socket]:
        return []

    def on_readable(self, sock: socket.socket, now: float) -> list[tuple[Peer, bytes]]:
        raise NotImplementedError

    def on_writable(self, sock: socket.socket) -> None:
        """Flush what a slow TCP reader left queued."""

    def send(self, peer: Peer, data: bytes) -> None:
        raise NotImplementedError

    def flush(self) -> None:
        """Put on the wire what `send` queued during this loop round."""

    def housekeeping(self, now: float) -> None:
        """Forget silent UDP peers, reconnect TCP clients."""

    def close(self) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        host, port = self.address
        return f"{self.endpoint.kind}:{host}:{port}"


class UdpLink(MockLink):
    """udpin (learn peers from what arrives) or udpout (one fixed peer, plus any that answer)."""

    def __init__(self, endpoint: Endpoint, index: int, codec_factory: CodecFactory) -> None:
        super().__init__(endpoint, index, codec_factory)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.fixed: tuple[str, int] | None = None
        try:
            if endpoint.kind == "udpin":
                self.sock.bind((endpoint.host, endpoint.port))
            else:
                self.fixed = (socket.gethostbyname(endpoint.host), endpoint.port)
                self.sock.bind(("127.0.0.1" if self.fixed[0].startswith("127.") else "0.0.0.0", 0))
        except OSError as exc:
            self.sock.close()
            raise BadInput(f"--link {endpoint}: cannot bind: {exc.strerror or exc}") from None
        if self.fixed is not None:
            self.peers.append(Peer(self, self.fixed, codec_factory(), float("inf")))

    @property
    def address(self) -> tuple[str, int]:
        host, port = self.sock.getsockname()[:2]
        if self.fixed is not None:
            return self.fixed
        return host, port

    def read_sockets(self) -> list[socket.socket]:
        return [self.sock]

    def _peer_for(self, address: tuple[str, int], now: float) -> Peer:
        for peer in self.peers:
            if peer.address == address:
                if peer.last_heard != float("inf"):
                    peer.last_heard = now
                return peer
        peer = Peer(self, address, self.codec_factory(), now)
        self.peers.append(peer)
        return peer

    def on_readable(self, sock: socket.socket, now: float) -> list[tuple[Peer, bytes]]:
        out: list[tuple[Peer, bytes]] = []
        for _ in range(256):  # drain what is queued, but never starve the rest of the loop
            try:
                data, address = sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self.errors += 1
                break
            out.append((self._peer_for(address[:2], now), data))
        return out

    def send(self, peer: Peer, data: bytes) -> None:
        """Queue a frame; frames of one loop round travel together, as a telemetry radio
        packs them (and as ArduPilot SITL's UDP port does), which saves a syscall each."""
        if len(peer.backlog) + len(data) > UDP_DATAGRAM_BYTES:
            self._send_datagram(peer)
        peer.backlog += data

    def flush(self) -> None:
        for peer in self.peers:
            if peer.backlog:
                self._send_datagram(peer)

    def _send_datagram(self, peer: Peer) -> None:
        try:
            self.sock.sendto(peer.backlog, peer.address)
        except OSError:
            self.errors += 1  # a full buffer or an unreachable GCS: the datagram is lost, as on a radio
        peer.backlog = bytearray()

    def housekeeping(self, now: float) -> None:
        self.flush()
        self.peers = [p for p in self.peers if now - p.last_heard < UDP_PEER_EXPIRY_S]

    def close(self) -> None:
        self.sock.close()


class TcpLink(MockLink):
    """tcpin (accept any number of ground stations) or tcp (connect out, reconnect on loss)."""

    def __init__(self, endpoint: Endpoint, index: int, codec_factory: CodecFactory) -> None:
        super().__init__(endpoint, index, codec_factory)
        self.listener: socket.socket | None = None
        self._next_connect = 0.0
        if endpoint.kind == "tcpin":
            self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                self.listener.bind((endpoint.host, endpoint.port))
                self.listener.listen(8)
            except OSError as exc:
                self.listener.close()
                raise BadInput(f"--link {endpoint}: cannot listen: {exc.strerror or exc}") from None
            self.listener.setblocking(False)

    @property
    def address(self) -> tuple[str, int]:
        if self.listener is not None:
            host, port = self.listener.getsockname()[:2]
            return host, port
        return self.endpoint.host, self.endpoint.port

    def read_sockets(self) -> list[socket.socket]:
        socks = [p.sock for p in self.peers if p.sock is not None]
        if self.listener is not None:
            socks.append(self.listener)
        return socks

    def write_sockets(self) -> list[socket.socket]:
        return [p.sock for p in self.peers if p.sock is not None and p.backlog]

    def _adopt(self, sock: socket.socket, address: object, now: float) -> None:
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        peer = Peer(self, address, self.codec_factory(), now)
        peer.sock = sock
        self.peers.append(peer)

    def _drop(self, peer: Peer) -> None:
        with contextlib.suppress(OSError):
            if peer.sock is not None:
                peer.sock.close()
        if peer in self.peers:
            self.peers.remove(peer)

    def on_readable(self, sock: socket.socket, now: float) -> list[tuple[Peer, bytes]]:
        if sock is self.listener:
            try:
                conn, address = sock.accept()
            except OSError:
                return []
            self._adopt(conn, address, now)
            return []
        peer = next((p for p in self.peers if p.sock is sock), None)
        if peer is None:
            return []
        try:
            data = sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:
            data = b""
        if not data:
            self._drop(peer)
            return []
        peer.last_heard = now
        return [(peer, data)]

    def on_writable(self, sock: socket.socket) -> None:
        peer = next((p for p in self.peers if p.sock is sock), None)
        if peer is not None:
            self._flush(peer)

    def _flush(self, peer: Peer) -> None:
        assert peer.sock is not None
        try:
            sent = peer.sock.send(peer.backlog)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self._drop(peer)
            return
        del peer.backlog[:sent]

    def send(self, peer: Peer, data: bytes) -> None:
        if peer.sock is None:
            return
        if len(peer.backlog) + len(data) > MAX_TCP_BACKLOG_BYTES:
            self.errors += 1  # the reader stopped reading: drop rather than grow without bound
            return
        peer.backlog += data
        self._flush(peer)

    def housekeeping(self, now: float) -> None:
        if self.endpoint.kind != "tcp" or self.peers or now < self._next_connect:
            return
        self._next_connect = now + TCP_RECONNECT_S
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.settimeout(0.2)
        try:
            sock.connect((self.endpoint.host, self.endpoint.port))
        except OSError as exc:
            sock.close()
            if exc.errno not in (errno.ECONNREFUSED, errno.ETIMEDOUT, None):
                self.errors += 1
            return
        self._adopt(sock, (self.endpoint.host, self.endpoint.port), now)

    def close(self) -> None:
        for peer in list(self.peers):
            self._drop(peer)
        if self.listener is not None:
            self.listener.close()


def open_link(endpoint: Endpoint, index: int, codec_factory: CodecFactory) -> MockLink:
    if endpoint.kind in ("udpin", "udpout"):
        return UdpLink(endpoint, index, codec_factory)
    return TcpLink(endpoint, index, codec_factory)
