"""The vehicle's battery: a pack drained by what the airframe does, its monitor, its failsafe.

The pack (`Pack`, the mock's physics, given at launch as `--battery WH,CRUISE_W,HOLD_W` like
SITL's SIM_BATT_* parameters) holds `energy_wh` and the airframe draws `cruise_w` while it
flies a leg, `hold_w` while it hovers, climbs or descends in place, nothing on the ground.
The voltage stays at the full pack's (as SITL's with SIM_BATT_CAP_AH = 0), so current is
power over that voltage and capacity is energy over it.

The monitor reports what the firmware's does: consumed mAh and Wh, and the remaining
percentage against the *configured* capacity (ArduPilot BATT_CAPACITY, PX4 BAT1_CAPACITY),
in SYS_STATUS and BATTERY_STATUS. Its low-battery failsafe is the flavour's, with the
firmware's default of doing nothing: ArduPilot BATT_LOW_MAH / BATT_CRT_MAH with
BATT_FS_LOW_ACT / BATT_FS_CRT_ACT (AP_BattMonitor_Backend::update_failsafes); PX4
BAT_CRIT_THR / BAT_EMERGEN_THR with COM_LOW_BAT_ACT. Each level fires once until a reset.

MAV_CMD_BATTERY_RESET (param1 battery mask, param2 percentage) sets the consumed charge to
(100 - percentage) % of the capacity and clears the failsafe, as
GCS_MAVLINK::handle_command_battery_reset and AP_BattMonitor_Backend::reset_remaining do; a
swapped pack is full again. (PX4 has no such command; the mock accepts it for PX4 too, as
the stand-in for the pack change PX4 notices by its voltage.)

Energy is integrated exactly over the airframe's closed-form legs (`sitl_mock.kinematics`):
`Battery.on_leg` is told each leg as it ends, so nothing depends on how often the loop runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl_mock.fixed_wing_paths import CirclePiece
from sitl_mock.kinematics import Leg
from sitl_mock.params import MAV_PARAM_TYPE_INT32, Param
from uavmon.errors import BadInput

CELLS = 6
FULL_CELL_V = 4.2
PACK_V = CELLS * FULL_CELL_V  # 25.2 V, a full 6S pack
ON_GROUND_M = 0.05
MOVING_M = 0.01  # a leg shorter than this horizontally is a hover, a climb or a descent
ARDUPILOT_DEFAULT_MAH = 3300.0  # AP_BATT_MONITOR_BATTERY_CAPACITY
CMD_BATTERY_RESET = 42651
# ArduCopter BATT_FS_*_ACT: 1 Land, 2 RTL, 3 SmartRTL or RTL, 4 SmartRTL or Land, 6 DO_LAND_START or RTL,
# 7 Brake or Land (5 Terminate is not simulated: nothing happens)
ARDUPILOT_ACTIONS = {1: "land", 2: "rtl", 3: "rtl", 4: "land", 6: "rtl", 7: "land"}
LOW, CRITICAL = "low", "critical"


@dataclass(frozen=True)
class Pack:
    """The simulated pack and the airframe's draw on it."""

    energy_wh: float
    cruise_w: float
    hold_w: float

    @property
    def capacity_mah(self) -> float:
        return 1000.0 * self.energy_wh / PACK_V


def parse_pack(text: str, option: str = "--battery") -> Pack:
    """`WH,CRUISE_W,HOLD_W`, e.g. 200,400,444 (a 30-min quad); one line naming a bad value."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise BadInput(f"{option}: expected WH,CRUISE_W,HOLD_W (e.g. 200,400,444), got {text!r}")
    values = []
    for name, part in zip(("WH", "CRUISE_W", "HOLD_W"), parts, strict=True):
        try:
            value = float(part)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise BadInput(f"{option}: {name} must be a positive number, got {part!r}")
        values.append(value)
    return Pack(*values)


def battery_params(flavour: str, pack: Pack | None) -> list[Param]:
    """The monitor's and failsafe's parameters with the firmware's defaults (the capacity is
    the pack's, as its operator set it)."""
    i = MAV_PARAM_TYPE_INT32
    if flavour == "ardupilot":
        capacity = ARDUPILOT_DEFAULT_MAH if pack is None else round(pack.capacity_mah)
        return [Param("BATT_MONITOR", 4, i), Param("BATT_CAPACITY", capacity, i),
                Param("BATT_LOW_MAH", 0, i), Param("BATT_CRT_MAH", 0, i),
                Param("BATT_FS_LOW_ACT", 0, i), Param("BATT_FS_CRT_ACT", 0, i)]
    capacity = -1.0 if pack is None else round(pack.capacity_mah)
    return [Param("BAT1_CAPACITY", capacity), Param("BAT_LOW_THR", 0.15), Param("BAT_CRIT_THR", 0.07),
            Param("BAT_EMERGEN_THR", 0.05), Param("COM_LOW_BAT_ACT", 0, i)]


class Battery:
    """The pack's charge and the monitor's view of it (see the module docstring). `params`
    is the vehicle's table, read live, so a PARAM_SET takes effect at once."""

    def __init__(self, flavour: str, pack: Pack | None, params) -> None:
        self.flavour = flavour
        self.pack = pack
        self.params = params
        self.used_wh = 0.0
        self.power_w = 0.0
        self._t = 0.0
        self._fired: set[str] = set()

    # ---- the pack ------------------------------------------------------------------------
    def _power(self, leg: Leg, t: float) -> float:
        if self.pack is None:
            return 0.0
        if hasattr(leg, "pieces"):
            return self._wing_power(leg, t)
        moving = t < leg.t1 and math.dist(leg.start[:2], leg.end[:2]) > MOVING_M
        if moving:
            return self.pack.cruise_w
        up = leg.position(t)[2] if t < leg.t1 else leg.end[2]
        if t < leg.t1 and abs(leg.end[2] - leg.start[2]) > ON_GROUND_M:
            return self.pack.hold_w  # climbing or descending in place
        return self.pack.hold_w if up > ON_GROUND_M else 0.0

    def _wing_power(self, path, t: float) -> float:
        """A fixed wing's path (`sitl_mock.fixed_wing_paths.WingPath`): cruising on its way,
        holding once on the circle it ends in, nothing on the ground."""
        if path.position(t)[2] <= ON_GROUND_M and path.up1 <= ON_GROUND_M:
            return 0.0
        on_final_circle = t >= path.t1 and isinstance(path.pieces[-1], CirclePiece)
        return self.pack.hold_w if on_final_circle else self.pack.cruise_w

    def on_leg(self, leg: Leg, until: float) -> None:
        """The airframe flew `leg` up to `until` (a new leg starts there)."""
        self.advance(leg, until)

    def advance(self, leg: Leg, now: float) -> None:
        """Drain the pack over [last time, now] along `leg` (exactly: two pieces at most)."""
        start = self._t
        if now <= start:
            return
        self._t = now
        if self.pack is None:
            return
        split = min(max(leg.t1, start), now)
        for a, b in ((start, split), (split, now)):
            if b > a:
                self.used_wh += self._power(leg, a) * (b - a) / 3600.0
        self.power_w = self._power(leg, now)

    # ---- the monitor -----------------------------------------------------------------------
    @property
    def capacity_mah(self) -> float:
        name = "BATT_CAPACITY" if self.flavour == "ardupilot" else "BAT1_CAPACITY"
        configured = self.params[name]
        if configured > 0:
            return float(configured)
        return self.pack.capacity_mah if self.pack is not None else ARDUPILOT_DEFAULT_MAH

    @property
    def consumed_mah(self) -> float:
        return 1000.0 * self.used_wh / PACK_V

    @property
    def remaining_fraction(self) -> float:
        return min(1.0, max(0.0, 1.0 - self.consumed_mah / self.capacity_mah))

    @property
    def remaining_pct(self) -> int:
        """Whole percent, rounded down (AP_BattMonitor_Backend::capacity_remaining_pct)."""
        return int(100.0 * self.remaining_fraction + 1e-9)

    @property
    def voltage_v(self) -> float:
        return PACK_V

    @property
    def current_a(self) -> float:
        return self.power_w / PACK_V

    def reset(self, mask: int, percentage: float) -> bool:
        """MAV_CMD_BATTERY_RESET: battery 1 (mask bit 0) to `percentage`; the failsafe cleared."""
        if mask & 1:
            pct = min(100.0, max(0.0, percentage))
            self.used_wh = (100.0 - pct) / 100.0 * self.capacity_mah * PACK_V / 1000.0
            self._fired.clear()
        return True

    # ---- the failsafe ----------------------------------------------------------------------
    def failsafe_due(self) -> tuple[str, str] | None:
        """(level, action) of a failsafe level reached now and not fired yet, action one of
        "rtl", "land" or "" (warn only); None when nothing is due. Marks it fired."""
        levels = self._levels()  # the most urgent first; it covers the ones below it
        for k, (level, action) in enumerate(levels):
            if level not in self._fired:
                self._fired.update(name for name, _ in levels[k:])
                return level, action
        return None

    def _levels(self) -> list[tuple[str, str]]:
        p = self.params
        reached = []
        if self.flavour == "ardupilot":
            left_mah = self.capacity_mah - self.consumed_mah
            for level, mah, act in ((CRITICAL, "BATT_CRT_MAH", "BATT_FS_CRT_ACT"),
                                    (LOW, "BATT_LOW_MAH", "BATT_FS_LOW_ACT")):
                if p[mah] > 0 and left_mah < p[mah]:
                    reached.append((level, ARDUPILOT_ACTIONS.get(int(p[act]), "")))
            return reached
        left = self.remaining_fraction
        act = int(p["COM_LOW_BAT_ACT"])
        if left < p["BAT_EMERGEN_THR"]:
            reached.append(("emergency", "land" if act in (2, 3) else ""))
        if left < p["BAT_CRIT_THR"]:
            reached.append((CRITICAL, {2: "land", 3: "rtl"}.get(act, "")))
        if left < p["BAT_LOW_THR"]:
            reached.append((LOW, ""))
        return reached

    def failsafe_text(self, level: str) -> str:
        if self.flavour == "ardupilot":  # AP_BattMonitor::check_failsafes
            return f"Battery 1 is {level} {self.voltage_v:.2f}V used {self.consumed_mah:.0f} mAh"
        return {LOW: "Low battery level! Return advised", CRITICAL: "Critical battery level!",
                "emergency": "Emergency battery level! Landing now"}[level]
