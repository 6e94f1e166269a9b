"""The one place a pymavlink connection is opened from a validated connection string.

Why one place: the vehicle's link and the heads' radio both talk to vehicles that go away
and come back, and pymavlink's own reconnects stall and print on stdout; here TCP gets
`ReconnectingTcp` and serial `ReopeningSerial`, and UDP needs none (it has no connection).
"""

from __future__ import annotations

import contextlib
import io

from uavmon.errors import OperationFailed
from uavmon.mavlink.connstr import ConnectionSpec
from uavmon.mavlink.serial_client import ReopeningSerial
from uavmon.mavlink.tcp_client import ReconnectingTcp
from uavmon.mavlink.wire import mavutil


def open_connection(spec: ConnectionSpec, source_system: int, source_component: int):
    """A pymavlink connection for `spec` (OperationFailed, naming it, if it cannot be opened)."""
    ids = dict(source_system=source_system, source_component=source_component)
    try:
        if spec.scheme == "serial":
            return ReopeningSerial(spec.device, spec.baud, **ids)
        if spec.scheme == "tcp":
            # pymavlink prints each refused first attempt on stdout; stdout is for results.
            with contextlib.redirect_stdout(io.StringIO()):
                return ReconnectingTcp(f"{spec.host}:{spec.port}", retries=3, **ids)
        return mavutil.mavlink_connection(spec.pymavlink_device, **ids)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise OperationFailed(f"cannot open {spec.text!r}: {reason}") from exc
