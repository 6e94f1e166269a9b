"""Validate pymavlink connection strings before pymavlink sees them.

pymavlink treats anything it does not recognise as a serial device or even a log file to
*read*, so a typo such as ``udpin:14550`` would silently replay a file or hang on a missing
port. Here every accepted form is spelled out, and anything else is a `BadInput` naming the
string and what was expected:

- ``udpin:HOST:PORT`` listen (the usual GCS side: ``udpin:0.0.0.0:14550``); ``udp:HOST:PORT``
  is pymavlink's legacy spelling of the same
- ``udpout:HOST:PORT`` send to a vehicle that listens; ``udpbcast:HOST:PORT`` broadcast
- ``tcp:HOST:PORT`` connect (SITL: ``tcp:127.0.0.1:5760``); ``tcpin:HOST:PORT`` listen
- ``DEVICE[,BAUD]`` serial, e.g. ``/dev/ttyUSB0,57600`` or ``COM3,115200`` (default 57600);
  also any other absolute path that names a character device, such as a link to one
  (socat's ``pty,link=/tmp/ttyV0``)

Port 0 is allowed for the listening forms (the OS picks a free port; tests use it).
"""

from __future__ import annotations

import os
import re
import stat
from dataclasses import dataclass

from uavmon.errors import BadInput

NETWORK_SCHEMES = ("udpin", "udpout", "udp", "udpbcast", "tcp", "tcpin")
LISTENING_SCHEMES = ("udpin", "udp", "tcpin")
DEFAULT_BAUD = 57600
_HOST = re.compile(r"^(?:[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)(?:\.[A-Za-z0-9-]{1,63})*$")
_SERIAL = re.compile(r"^(?:/dev/[^\s,]+|COM\d+|\\\\\.\\COM\d+)$", re.IGNORECASE)
_EXAMPLES = "udpin:0.0.0.0:14550, udpout:HOST:PORT, tcp:HOST:5760, tcpin:HOST:PORT or /dev/ttyUSB0,57600"


@dataclass(frozen=True)
class ConnectionSpec:
    """A validated connection: either network (scheme, host, port) or serial (device, baud)."""

    text: str
    scheme: str  # one of NETWORK_SCHEMES, or "serial"
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 0

    @property
    def pymavlink_device(self) -> str:
        """The device argument for `mavutil.mavlink_connection`."""
        if self.scheme == "serial":
            return self.device
        return f"{self.scheme}:{self.host}:{self.port}"

    @property
    def listens(self) -> bool:
        return self.scheme in LISTENING_SCHEMES


def parse_connection(text: str, option: str = "--connect") -> ConnectionSpec:
    """Parse and check a connection string; raise `BadInput` naming it when malformed."""
    raw = text.strip()

    def bad(why: str) -> BadInput:
        return BadInput(f"{option}: bad connection string {text!r}: {why} (expected {_EXAMPLES})")

    if not raw:
        raise bad("empty")
    if "://" in raw:
        scheme = raw.split("://", 1)[0]
        rest = raw.split("://", 1)[1]
        hint = f"{scheme}:{rest}" if scheme in NETWORK_SCHEMES else None
        raise bad("that is MAVSDK's URL form" + (f"; pymavlink spells it {hint!r}" if hint else ""))
    scheme, sep, rest = raw.partition(":")
    if sep and scheme.lower() in NETWORK_SCHEMES:
        return _network(text, scheme.lower(), rest, bad)
    device = raw.split(",", 1)[0]
    if _SERIAL.match(device) or _is_character_device(device):
        return _serial(text, raw, bad)
    if re.match(r"^[\w.-]+:\d+$", raw):
        raise bad("no scheme; say udpin:, udpout:, tcp: or tcpin: in front of HOST:PORT")
    raise bad("unknown scheme" if sep else "not a network address or a serial device")


def _network(text: str, scheme: str, rest: str, bad) -> ConnectionSpec:
    host, sep, port_text = rest.rpartition(":")
    if not sep:
        if rest.isdigit():
            raise bad(f"missing host before port {rest} (e.g. {scheme}:0.0.0.0:{rest})")
        raise bad("missing ':PORT'" if rest else "missing HOST:PORT")
    if not host:
        raise bad("missing host before ':PORT'")
    if not _HOST.match(host):
        raise bad(f"invalid host {host!r}")
    if not port_text.isdigit():
        raise bad(f"port {port_text!r} is not a number")
    port = int(port_text)
    if port > 65535 or (port == 0 and scheme not in LISTENING_SCHEMES):
        raise bad(f"port {port} out of range 1..65535")
    return ConnectionSpec(text=text, scheme=scheme, host=host, port=port)


def _is_character_device(path: str) -> bool:
    """An absolute path outside /dev that leads to a serial port (a terminal device)."""
    if not os.path.isabs(path):
        return False
    try:
        return stat.S_ISCHR(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def _serial(text: str, raw: str, bad) -> ConnectionSpec:
    device, sep, baud_text = raw.partition(",")
    baud = DEFAULT_BAUD
    if sep:
        if not baud_text.isdigit() or int(baud_text) <= 0:
            raise bad(f"baud rate {baud_text!r} is not a positive number")
        baud = int(baud_text)
    return ConnectionSpec(text=text, scheme="serial", device=device, baud=baud)
