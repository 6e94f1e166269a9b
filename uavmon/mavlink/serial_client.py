"""A serial link (a USB telemetry radio) that is reopened quietly when the device comes back.

Why not pymavlink's own: with ``autoreconnect`` its `mavserial` tries to reopen only when a
write fails and prints "Device … is dead" and "… reopened OK" on stdout, which is for
results; a read from a device that went away raises on every call. `ReopeningSerial`
keeps pymavlink's parsing, packing and signing and owns only the port: the first failure
closes it (one warning in the log), and reads and writes then try to open the same path
again at most every `RETRY_S`. The same path is what comes back: udev's
``/dev/serial/by-id/…`` names a radio, not the order it was plugged in.
"""

from __future__ import annotations

import contextlib
import logging
import time

import serial

from uavmon.mavlink.wire import mavutil

log = logging.getLogger("uavmon.mavlink")

RETRY_S = 0.5  # between attempts to open the device again


class ReopeningSerial(mavutil.mavserial):
    """pymavlink's serial link with a quiet reopen (see the module docstring)."""

    def __init__(self, device: str, baud: int, **kwargs) -> None:
        super().__init__(device, baud=baud, autoreconnect=False, **kwargs)
        self.reopens = 0
        self._away = False
        self._next_attempt = 0.0

    def recv(self, n: int | None = None) -> bytes:
        if self._away and not self._reopen():
            return b""
        try:
            return super().recv(n)
        except OSError:  # serial.SerialException is one: unplugged, or the driver gone
            self._went_away()
            return b""

    def write(self, buf) -> int:
        if self._away and not self._reopen():
            return -1  # the radio is away: dropped, as a radio out of range drops it
        try:
            return self.port.write(bytes(buf))
        except OSError:
            self._went_away()
            return -1

    def _went_away(self) -> None:
        if not self._away:
            log.warning("the serial device %s stopped answering; opening it again every %g s",
                        self.device, RETRY_S)
        self._away = True
        with contextlib.suppress(OSError):
            self.port.close()
        self.fd = None  # mavfile.select then sleeps briefly instead of selecting a closed port

    def _reopen(self) -> bool:
        now = time.monotonic()
        if now < self._next_attempt:
            return False
        self._next_attempt = now + RETRY_S
        try:  # opened at 1200 baud and then set, as pymavlink first opens it (a kernel quirk)
            port = serial.Serial(self.device, 1200, timeout=0, dsrdtr=False, rtscts=False, xonxoff=False)
        except OSError:
            return False
        self.port = port
        self.fd = port.fileno()
        mavutil.set_close_on_exec(self.fd)
        self.set_baudrate(self.baud)
        self._away = False
        self.reopens += 1
        log.warning("the serial device %s is back", self.device)
        return True
