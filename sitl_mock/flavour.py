"""The mock's autopilot flavours, as classes: which firmware each `--autopilot` name plays.

    Firmware (sitl_mock.firmware)                 what every firmware has
    ├── ArduPilotFirmware (sitl_mock.firmware_ardupilot)   the ArduPilot mission protocol, arming
    │   ├── ArduCopterFirmware                    --autopilot ardupilot
    │   └── ArduPlaneFirmware (sitl_mock.firmware_arduplane)  --autopilot arduplane (fixed wing)
    └── PX4Firmware (sitl_mock.firmware_px4)      --autopilot px4

The vehicle asks its firmware (attributes and methods) wherever two firmwares differ; it never
asks which one it is. uavmon's own `uavmon.mavlink.flavour` is the ground station's side.
"""

from __future__ import annotations

from sitl_mock.firmware import Firmware
from sitl_mock.firmware_ardupilot import COPTER_MODES, ArduCopterFirmware, ArduPilotFirmware
from sitl_mock.firmware_arduplane import PLANE_MODES, ArduPlaneFirmware
from sitl_mock.firmware_px4 import PX4_MODES, PX4Firmware, px4_custom_mode

FLAVOURS: dict[str, Firmware] = {f.name: f for f in (ArduCopterFirmware(), PX4Firmware(),
                                                      ArduPlaneFirmware())}

__all__ = ["COPTER_MODES", "FLAVOURS", "PLANE_MODES", "PX4_MODES", "ArduCopterFirmware",
           "ArduPilotFirmware", "ArduPlaneFirmware", "Firmware", "PX4Firmware", "px4_custom_mode"]
