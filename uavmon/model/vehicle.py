"""Vehicle profiles: what the aircraft can do on one battery, and what a swap costs.

The paper's UAV flies for ever (`unlimited`, the default, so its results stay as they are).
A real one has a battery: `energy_wh` usable watt-hours, spent at `cruise_w` while flying and
at `hold_w` while holding over a cluster head (a hover, or for a fixed-wing a loiter circle of
`loiter_radius_m`), with `reserve` of the battery kept for the landing, and `turnaround_min` on
the ground at home for a swap or a charge. A fixed-wing also turns at most `turn_rate_deg_s`,
so a leg's time includes the turn onto it.

A profile is a frozen dataclass; `builtin(name)` gives the built-in ones and `load_profile`
reads a user's TOML file (every key checked; one `BadInput` line naming the file, the key and
the value). `profile_toml` writes the commented TOML a user copies and edits; reading it back
gives the same profile.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from uavmon.errors import BadInput

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

MULTIROTOR = "multirotor"
FIXED_WING = "fixed-wing"
KINDS = (MULTIROTOR, FIXED_WING)
UNLIMITED = "unlimited"
NOMINAL_WH = 100.0  # the battery of a profile given in minutes: only the ratios matter
MAX_SPEED_MPS = 340.0


@dataclass(frozen=True)
class VehicleProfile:
    """One aircraft; `energy_wh` is inf for the paper's never-landing UAV."""

    name: str
    kind: str = MULTIROTOR
    cruise_speed_mps: float | None = None  # None: the scenario's speed (--speed, else the paper's)
    energy_wh: float = math.inf
    cruise_w: float = 1.0
    hold_w: float = 1.0
    reserve: float = 0.0  # share of energy_wh never spent in flight
    turnaround_min: float = 0.0
    loiter_radius_m: float | None = None  # fixed-wing only
    turn_rate_deg_s: float | None = None  # fixed-wing only

    @property
    def limited(self) -> bool:
        """Does this aircraft ever have to land? (False: the paper's UAV.)"""
        return math.isfinite(self.energy_wh)

    @property
    def fixed_wing(self) -> bool:
        return self.kind == FIXED_WING

    @property
    def reserve_wh(self) -> float:
        return self.reserve * self.energy_wh if self.limited else 0.0

    @property
    def cruise_minutes(self) -> float:
        return 60.0 * self.energy_wh / self.cruise_w

    @property
    def hold_minutes(self) -> float:
        return 60.0 * self.energy_wh / self.hold_w

    @property
    def turnaround_s(self) -> float:
        return 60.0 * self.turnaround_min

    def to_dict(self) -> dict[str, Any]:
        """The profile for result JSON (`parameters.vehicle`); an unlimited battery is null."""
        data = {f.name: getattr(self, f.name) for f in fields(self)}
        if not self.limited:
            data["energy_wh"] = None
        return data


_BUILTIN = {
    UNLIMITED: VehicleProfile(UNLIMITED),
    # A survey quadcopter: 30 min cruising, 27 min hovering on a 200 Wh pack, 10-min swaps.
    "quad": VehicleProfile("quad", MULTIROTOR, cruise_speed_mps=15.0, energy_wh=200.0, cruise_w=400.0,
                           hold_w=444.0, reserve=0.15, turnaround_min=10.0),
    # The paper's aircraft (a Bayraktar mini class fixed-wing): 60 km/h, 2 h on a 300 Wh pack,
    # loitering in 40-m circles at up to 25 deg/s (a 35 deg bank), 20-min turnaround. The circle
    # stays inside the heads' 50-m range with room for the ~10 % an autopilot flies outside it
    # (ArduPlane SITL: 107 m for a 96-m circle), which a circle of the range itself would not have.
    FIXED_WING: VehicleProfile(FIXED_WING, FIXED_WING, cruise_speed_mps=60.0 / 3.6, energy_wh=300.0,
                               cruise_w=150.0, hold_w=165.0, reserve=0.15, turnaround_min=20.0,
                               loiter_radius_m=40.0, turn_rate_deg_s=25.0),
}


def builtin_names() -> list[str]:
    return list(_BUILTIN)


def builtin(name: str) -> VehicleProfile | None:
    return _BUILTIN.get(name)


def vehicle_profile(text: str | None, option: str = "--vehicle") -> VehicleProfile:
    """--vehicle NAME|FILE: a built-in profile, else a TOML file; unlimited when not given."""
    if text is None:
        return _BUILTIN[UNLIMITED]
    raw = str(text).strip()
    found = _BUILTIN.get(raw)
    if found is not None:
        return found
    path = Path(raw)
    if not path.is_file():
        raise BadInput(f"{option}: {text!r} is neither a built-in profile ({', '.join(_BUILTIN)}) "
                       "nor a TOML file")
    return load_profile(path)


# -- the TOML form -------------------------------------------------------------------------
_NUMBERS: dict[str, tuple[float, float, bool, str]] = {
    # key: (low, high, low included, what it is)
    "cruise_speed_mps": (0.0, MAX_SPEED_MPS, False, "cruise speed, m/s (--speed overrides it)"),
    "energy_wh": (0.0, math.inf, False, "usable energy of a full battery, Wh (inf: never lands)"),
    "cruise_w": (0.0, 1e6, False, "power drawn cruising, W"),
    "hold_w": (0.0, 1e6, False, "power drawn holding over a cluster head (hover, or loiter), W"),
    "cruise_min": (0.0, 1e5, False, "instead of energy and power: minutes of cruising on a full battery"),
    "hold_min": (0.0, 1e5, False, "and minutes of holding on a full battery"),
    "reserve": (0.0, 0.95, True, "share of the battery kept for landing, 0 to 0.95"),
    "turnaround_min": (0.0, 1e5, True, "minutes on the ground at home to swap or charge"),
    "loiter_radius_m": (0.0, 1e4, False, "fixed-wing: radius of the loiter over a cluster head, m"),
    "turn_rate_deg_s": (0.0, 360.0, False, "fixed-wing: the fastest turn, degrees per second"),
}
_KEYS = ("name", "kind", *_NUMBERS)
_FIXED_WING_ONLY = ("loiter_radius_m", "turn_rate_deg_s")


def load_profile(path: Path) -> VehicleProfile:
    """A profile from a TOML file; BadInput names the file, the key and the value."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInput(f"--vehicle {path}: cannot read it: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise BadInput(f"--vehicle {path}: not TOML: {exc}") from None
    return profile_from_mapping(data, str(path), default_name=path.stem)


def profile_from_mapping(data: dict[str, Any], where: str, default_name: str = "custom") -> VehicleProfile:
    """Check every key and value of a parsed profile (see `_NUMBERS` for the ranges)."""
    for key, value in data.items():
        if key not in _KEYS:
            raise BadInput(f"--vehicle {where}: unknown key {key!r} (known: {', '.join(_KEYS)})")
        if key in _NUMBERS:
            _check_number(where, key, value)
        elif not isinstance(value, str) or not value.strip():
            raise BadInput(f"--vehicle {where}: {key} = {value!r}: expected a non-empty string")
    kind = data.get("kind", MULTIROTOR)
    if kind not in KINDS:
        raise BadInput(f"--vehicle {where}: kind = {kind!r}: expected {' or '.join(KINDS)}")
    energy, cruise_w, hold_w = _endurance(data, where)
    fixed_wing = kind == FIXED_WING
    for key in _FIXED_WING_ONLY:
        if fixed_wing and key not in data:
            raise BadInput(f"--vehicle {where}: a fixed-wing needs {key}")
        if not fixed_wing and key in data:
            raise BadInput(f"--vehicle {where}: {key} = {data[key]!r}: only a fixed-wing has it")
    if fixed_wing and "cruise_speed_mps" not in data:
        raise BadInput(f"--vehicle {where}: a fixed-wing needs cruise_speed_mps (it cannot fly slower)")

    def number(key: str) -> float | None:
        return None if key not in data else float(data[key])

    return VehicleProfile(
        name=str(data.get("name", default_name)).strip(), kind=kind,
        cruise_speed_mps=number("cruise_speed_mps"), energy_wh=energy, cruise_w=cruise_w, hold_w=hold_w,
        reserve=float(data.get("reserve", 0.2)), turnaround_min=float(data.get("turnaround_min", 0.0)),
        loiter_radius_m=number("loiter_radius_m"), turn_rate_deg_s=number("turn_rate_deg_s"))


def _check_number(where: str, key: str, value: Any) -> None:
    low, high, low_included, _ = _NUMBERS[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInput(f"--vehicle {where}: {key} = {value!r}: expected a number")
    if math.isnan(value) or (math.isinf(value) and key != "energy_wh"):
        raise BadInput(f"--vehicle {where}: {key} = {value!r}: expected a finite number")
    above_low = value >= low if low_included else value > low
    if not (above_low and value <= high):
        bracket = "[" if low_included else "("
        raise BadInput(f"--vehicle {where}: {key} = {value!r}: must be within {bracket}{low:g}, {high:g}]")


def _endurance(data: dict[str, Any], where: str) -> tuple[float, float, float]:
    """(energy_wh, cruise_w, hold_w) from either the energy form or the minutes form."""
    energy_form = [k for k in ("energy_wh", "cruise_w", "hold_w") if k in data]
    minutes_form = [k for k in ("cruise_min", "hold_min") if k in data]
    if energy_form and minutes_form:
        raise BadInput(f"--vehicle {where}: give the endurance either as energy_wh, cruise_w and hold_w "
                       f"or as cruise_min and hold_min, not both ({', '.join(energy_form + minutes_form)})")
    if minutes_form:
        if len(minutes_form) != 2:
            raise BadInput(f"--vehicle {where}: cruise_min and hold_min go together")
        return NOMINAL_WH, 60.0 * NOMINAL_WH / data["cruise_min"], 60.0 * NOMINAL_WH / data["hold_min"]
    if len(energy_form) != 3:
        missing = sorted({"energy_wh", "cruise_w", "hold_w"} - set(energy_form))
        raise BadInput(f"--vehicle {where}: missing {', '.join(missing)} (or give cruise_min and hold_min)")
    return float(data["energy_wh"]), float(data["cruise_w"]), float(data["hold_w"])


def profile_toml(profile: VehicleProfile) -> str:
    """The profile as commented TOML: `load_profile` of this text gives the same profile."""
    lines = [f"# uavmon vehicle profile {profile.name!r}: copy it, edit it, fly it with --vehicle FILE.",
             "# Endurance as energy and power (below), or instead as cruise_min and hold_min.",
             f"name = {_toml_str(profile.name)}", f"# {' or '.join(KINDS)}",
             f"kind = {_toml_str(profile.kind)}"]
    keys = ("cruise_speed_mps", "energy_wh", "cruise_w", "hold_w", "reserve", "turnaround_min")
    for key in keys + (_FIXED_WING_ONLY if profile.fixed_wing else ()):
        lines.append(f"# {_NUMBERS[key][3]}")
        value = getattr(profile, key)
        if value is None:
            lines.append(f"# {key} = (not set: the scenario's)")
        else:
            lines.append(f"{key} = {_toml_number(value)}")
    if profile.limited:
        lines.append(f"# that is {profile.cruise_minutes:.1f} min cruising or {profile.hold_minutes:.1f} min "
                     f"holding, landing with {100 * profile.reserve:g} % left")
    return "\n".join(lines) + "\n"


def _toml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _toml_number(value: float) -> str:
    if math.isinf(value):
        return "inf"
    return repr(float(value))
