"""A serial telemetry radio for the tests: a pseudo-terminal wired to a vehicle's UDP link.

What a USB radio is to a ground station, a pty is here: uavmon opens `path` as a serial
device (`/dev/pts/N,57600`), and every byte it writes reaches the vehicle's `udpin` port as
datagrams, and back. Real bytes through the kernel's tty layer (set raw, as a radio's port is);
nothing of uavmon or pymavlink is stood in for.
"""

from __future__ import annotations

import contextlib
import os
import select
import socket
import threading
import tty


class SerialRadio:
    """A pty whose other end relays to 127.0.0.1:`vehicle_port` over UDP (see the module docstring)."""

    def __init__(self, vehicle_port: int) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line editing: bytes pass as they are
        os.set_blocking(self._master, False)  # a full tty buffer drops, as a radio's does
        self.path = os.ttyname(self._slave)
        self._udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._udp.connect(("127.0.0.1", vehicle_port))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._relay, name="serial-radio", daemon=True)

    def __enter__(self) -> SerialRadio:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.unplug()

    def unplug(self) -> None:
        """Gone, as a USB radio pulled out: its tty reads and writes fail from now on. Once:
        closed again, its descriptors' numbers may already belong to another radio."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(2)
        for fd in (self._master, self._slave):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._udp.close()

    def _relay(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master, self._udp], [], [], 0.05)
            with contextlib.suppress(OSError):  # a vehicle not up yet refuses: as a radio, drop it
                if self._master in ready:
                    self._udp.send(os.read(self._master, 4096))
                if self._udp in ready:
                    os.write(self._master, self._udp.recv(65536))
