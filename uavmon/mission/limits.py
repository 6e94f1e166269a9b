"""The limits a mission must keep (altitude, item count); cheap to import for the CLI."""

from __future__ import annotations

import math
from dataclasses import dataclass

from uavmon.errors import BadInput

# ArduPilot keeps 650 mission items on common boards' storage (seq 0 is home), so 649 flight
# items; PX4 stores more. The limit is an option.
DEFAULT_MAX_ITEMS = 649
DEFAULT_ALT_LIMIT_M = 120.0


@dataclass(frozen=True)
class Limits:
    alt_limit_m: float = DEFAULT_ALT_LIMIT_M
    max_items: int = DEFAULT_MAX_ITEMS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.alt_limit_m) and self.alt_limit_m > 0):
            raise BadInput(f"--alt-limit: must be a positive number of metres, got {self.alt_limit_m}")
        if self.max_items < 1:
            raise BadInput(f"--max-items: must be at least 1, got {self.max_items}")
