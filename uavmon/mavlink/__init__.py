"""The ground-station side of MAVLink: connect, detect the autopilot, missions, commands.

Public API (import from here; pymavlink itself only through `uavmon.mavlink.wire`):

- `Vehicle.connect(conn, ...)` -> `Vehicle`: missions (`upload_mission`, `download_mission`,
  `clear_mission`, `set_current`, `append_mission`), flight (`arm`, `disarm`, `set_mode`,
  `takeoff`, `start_mission`, `goto`, `return_to_launch`, `land`), waits (`wait_altitude`,
  `wait_reached`, `wait_current`, `wait_until`) and live `telemetry`.
- `FlightMode`: the flavour-neutral modes. `TransferSettings`, `CommandSettings`: timeouts.
- Errors (all `uavmon.errors.OperationFailed`): `LinkTimeout`, `VehicleLost`,
  `CommandRejected`, `MissionTransferFailed`, `ModeUnavailable`.
- `parse_connection` (connection strings), `key_from_options` (signing keys).

The rule for which clock a timeout runs on is in `uavmon.mavlink.deadline`. Names are
loaded lazily so that importing this package (for instance from a CLI parser) does not
import pymavlink.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Vehicle": "vehicle", "FlightMode": "flavour", "TransferSettings": "mission_protocol",
    "CommandSettings": "commands", "MissionDownload": "missions", "LinkTimeout": "errors",
    "VehicleLost": "errors", "CommandRejected": "errors", "MissionTransferFailed": "errors",
    "ModeUnavailable": "errors", "MavlinkError": "errors", "parse_connection": "connstr",
    "ConnectionSpec": "connstr", "key_from_options": "signing", "SigningKey": "signing",
    "Link": "link", "Deadline": "deadline", "VehicleClock": "deadline",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'uavmon.mavlink' has no attribute {name!r}")
    return getattr(importlib.import_module(f"uavmon.mavlink.{module}"), name)
