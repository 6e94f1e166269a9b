"""`uavmon-fly --mock --gcs CONN`: the extra links the mock vehicle opens for watching ground stations.

A real autopilot has several telemetry ports (ArduPilot's SERIALn, SITL's `--serial1
udpclient:...`); each ground station on its own port gets its own replies, so uavmon and a
QGroundControl that both call themselves system 255, component 190 never see each other's
COMMAND_ACK or MISSION_ACK. The mock does the same: every `--gcs` string becomes one more
`--link` of the vehicle. The strings are read from the vehicle's side, as ArduPilot SITL and
MAVProxy's `--out` read them: `udpout:127.0.0.1:14550` sends to a QGroundControl listening on
its default port; `udpin:`/`tcpin:` wait for a ground station to connect; `tcp:` connects to one.

Everything is checked here, before the mock starts: one line naming `--gcs` and the value.
"""

from __future__ import annotations

import socket
from collections.abc import Sequence

from uavmon.errors import BadInput

SERVED = ("udpout", "udpin", "tcpin", "tcp")  # what sitl_mock.transport opens ("udp" is udpin)
REAL_VEHICLE_HINT = ("--gcs is for --mock; to share a real vehicle between uavmon and a ground station, "
                     "fan its link out with MAVProxy (--out) or mavlink-router and give uavmon one output "
                     "(see docs/closed-loop.md, 'Watching from a ground station')")


def gcs_links(texts: Sequence[str] | None, mock: bool) -> tuple[str, ...]:
    """The `--gcs` values as the mock's `--link` strings; `BadInput` for the first bad one."""
    if not texts:
        return ()
    if not mock:
        raise BadInput(REAL_VEHICLE_HINT)
    links: list[str] = []
    for text in texts:
        link = gcs_link(text)
        if link in links and not link.endswith(":0"):
            raise BadInput(f"--gcs: {text!r} is given twice")
        links.append(link)
    return tuple(links)


def gcs_link(text: str) -> str:
    """One `--gcs` value, checked as every connection string is, then for what the mock serves."""
    from uavmon.mavlink.connstr import parse_connection

    spec = parse_connection(text, option="--gcs")
    scheme = "udpin" if spec.scheme == "udp" else spec.scheme
    if scheme not in SERVED:
        what = "a serial port" if scheme == "serial" else f"{scheme}:"
        raise BadInput(f"--gcs: the mock vehicle cannot serve {what} ({text.strip()!r}); "
                       "use udpout:HOST:PORT (to a GCS that listens), udpin:, tcpin: or tcp:")
    try:
        host = socket.gethostbyname(spec.host)
    except OSError:
        raise BadInput(f"--gcs: cannot resolve host {spec.host!r} in {text.strip()!r}") from None
    return f"{scheme}:{host}:{spec.port}"
