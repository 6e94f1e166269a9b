"""A TCP client link to a vehicle that may go away and come back, without stalling or printing.

Why not pymavlink's own reconnect: with ``autoreconnect`` its `mavtcp` reconnects inside
`recv()` and `write()`, trying a few times with a one-second sleep between attempts. Our
reader and every sender share one I/O lock (see `link`), so while a vehicle is away
(rebooting, a MAVProxy restarting) that sleep held the lock for seconds: our heartbeat went
unsent and the heartbeat-loss check behind it ran late, so a vehicle back within those
seconds was never seen to go. It also prints each attempt ("EOF on TCP socket", "Attempting
reconnect") on stdout, which is for results.

`ReconnectingTcp` keeps pymavlink's parsing, packing and signing and owns only the socket:
a peer that closed or reset is dropped at once, writes while it is away go nowhere (as on a
radio out of range), and the reader tries a non-blocking connect at most every
`RETRY_S`, adopting the socket when it completes.
"""

from __future__ import annotations

import errno
import select
import socket
import time

from uavmon.mavlink.wire import mavutil

RETRY_S = 0.25  # between connection attempts while the peer is away
CONNECT_TIMEOUT_S = 3.0  # an attempt not completed by then is abandoned (a remote, slow host)
_IN_PROGRESS = frozenset({0, errno.EINPROGRESS, errno.EWOULDBLOCK, errno.EALREADY})


class ReconnectingTcp(mavutil.mavtcp):
    """pymavlink's TCP client with a reconnect that never blocks (see the module docstring)."""

    def __init__(self, host_port: str, **kwargs) -> None:
        # The first connection is made as pymavlink makes it (a few tries a second apart):
        # at start-up nothing else is waiting on this link yet.
        super().__init__(host_port, autoreconnect=False, **kwargs)
        self.reconnects = 0
        self._pending: tuple[socket.socket, float] | None = None
        self._next_attempt = 0.0

    # ---- reading, writing: a peer that closed or reset is dropped at once ------------------

    # (Each call holds its own reference to the socket: a sender thread may drop it meanwhile.)

    def recv(self, n: int | None = None) -> bytes:
        if self.port is None and not self._poll_connect():
            return b""
        port = self.port
        if port is None:
            return b""
        try:
            data = port.recv(self.mav.bytes_needed() if n is None else n)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:  # reset, timed out, unreachable
            self._drop(port)
            return b""
        if not data:  # the peer closed
            self._drop(port)
        return data

    def write(self, buf) -> None:
        port = self.port
        if port is None:
            return  # the peer is away: dropped, as a radio out of range drops it
        try:
            port.send(buf)
        except (BlockingIOError, InterruptedError):
            pass  # a full send buffer: dropped, as pymavlink drops it
        except OSError:
            self._drop(port)

    def reconnect(self) -> None:
        self._drop(self.port)  # if pymavlink asks: the next `recv` makes the attempt

    def _drop(self, port: socket.socket | None) -> None:
        if port is None or port is not self.port:
            return  # already dropped (and perhaps replaced)
        self.port = None
        self.fd = None  # mavfile.select then sleeps briefly instead of selecting a closed fd
        port.close()

    # ---- coming back ----------------------------------------------------------------------

    def _poll_connect(self) -> bool:
        """Start or check a non-blocking connect; True once a connection is adopted."""
        now = time.monotonic()
        if self._pending is None:
            if now < self._next_attempt:
                return False
            self._next_attempt = now + RETRY_S
            sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            sock.setblocking(False)
            if sock.connect_ex(self.destination_addr) not in _IN_PROGRESS:
                sock.close()
                return False
            self._pending = (sock, now + CONNECT_TIMEOUT_S)
        sock, give_up_at = self._pending
        _, writable, _ = select.select([], [sock], [], 0)
        if not writable:
            if now > give_up_at:
                self._abandon(sock)
            return False
        self._pending = None
        if sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR) != 0:  # refused, unreachable
            sock.close()
            return False
        self._adopt(sock)
        return True

    def _abandon(self, sock: socket.socket) -> None:
        sock.close()
        self._pending = None

    def _adopt(self, sock: socket.socket) -> None:
        sock.setsockopt(socket.SOL_TCP, socket.TCP_NODELAY, 1)
        mavutil.set_close_on_exec(sock.fileno())
        self.port = sock
        self.fd = sock.fileno()
        self.reconnects += 1

    def close(self) -> None:
        if self._pending is not None:
            self._abandon(self._pending[0])
        if self.port is not None:
            self.port.close()
            self.port = None
