"""What can go wrong between the ground station and a vehicle, as typed errors.

Every one is an `OperationFailed` (exit status 1): the request was well formed but the
vehicle or the link did not carry it out. Each message is one line that says what failed
and why (which item, which result code by name, how many retries), so the CLI can print it
as is and a script can branch on the type.
"""

from __future__ import annotations

from uavmon.errors import OperationFailed


class MavlinkError(OperationFailed):
    """Base of every failure of the MAVLink layer."""


class LinkTimeout(MavlinkError):
    """Nothing (or not the expected answer) came back within the time and retry budget."""


class VehicleLost(MavlinkError):
    """The vehicle's heartbeat stopped while we were waiting on it."""


class CommandRejected(MavlinkError):
    """The vehicle answered a command with a result other than ACCEPTED."""

    def __init__(self, command: str, result: str, reason: str | None = None,
                 attempts: int = 1) -> None:
        self.command = command
        self.result = result
        self.reason = reason
        self.attempts = attempts
        text = f"{command} rejected by the vehicle: {result}"
        if reason:
            text += f" ({reason})"
        if attempts > 1:
            text += f" after {attempts} attempts"
        super().__init__(text)


class MissionTransferFailed(MavlinkError):
    """An upload, download, clear or set-current did not complete.

    `stage` is what we were doing ("count", "item", "ack", "list", "clear", "verify" ...),
    `seq` the item involved (caller numbering) if any, `result` the MAV_MISSION_RESULT name
    the vehicle sent if it sent one, `retries` how many times we had resent.
    `vehicle_state` says what the vehicle holds afterwards, in words.
    """

    def __init__(self, operation: str, detail: str, *, stage: str = "", seq: int | None = None,
                 result: str | None = None, retries: int = 0, vehicle_state: str = "") -> None:
        self.operation = operation
        self.stage = stage
        self.seq = seq
        self.result = result
        self.retries = retries
        self.vehicle_state = vehicle_state
        text = f"{operation} failed: {detail}"
        if vehicle_state:
            text += f"; {vehicle_state}"
        super().__init__(text)


class ModeUnavailable(MavlinkError):
    """The flavour has no such flight mode, or the vehicle did not switch to it."""
