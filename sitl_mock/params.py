"""The parameters a ground station reads at connect, and the ones that steer the mock.

QGroundControl and MAVProxy fetch the whole list when they connect and MAVSDK reads a few, so
the vehicle answers PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET with the real names
and default values of the settings this mock honours (speeds, radii, RTL, failsafe). Setting
one changes the behaviour from then on. ArduPilot sends values C-cast to float
(PARAM_ENCODE_C_CAST); PX4 sends integers bytewise in the float (PARAM_ENCODE_BYTEWISE).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sitl_mock.firmware import MAV_PARAM_TYPE_INT32, MAV_PARAM_TYPE_REAL32

if TYPE_CHECKING:
    from sitl_mock.firmware import Firmware


@dataclass
class Param:
    name: str
    value: float
    type: int = MAV_PARAM_TYPE_REAL32


class ParamTable:
    """Ordered parameters with the flavour's wire encoding."""

    def __init__(self, flavour: Firmware, sysid: int, extra: list[Param] | None = None) -> None:
        self.flavour = flavour
        defaults = flavour.default_params(sysid) + list(extra or ())
        self.params = {p.name: p for p in defaults}
        self.order = [p.name for p in defaults]

    def __getitem__(self, name: str) -> float:
        return self.params[name].value

    def index(self, name: str) -> int:
        return self.order.index(name)

    def by_index(self, index: int) -> Param | None:
        return self.params[self.order[index]] if 0 <= index < len(self.order) else None

    def wire_value(self, p: Param) -> float:
        return self.flavour.wire_param(p)

    def decode_set(self, p: Param, wire: float) -> float | None:
        """The value a PARAM_SET carries, or None when it is not a number this param can take."""
        if p.type == MAV_PARAM_TYPE_INT32 and self.flavour.int_params_bytewise:
            return float(struct.unpack("<i", struct.pack("<f", wire))[0])
        if not math.isfinite(wire):
            return None
        return float(int(wire)) if p.type == MAV_PARAM_TYPE_INT32 else float(wire)
