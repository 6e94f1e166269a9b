"""What a flight costs on a vehicle's battery: the rules the simulator, planners and the
flight loop share, so what a planner budgets is what the simulator spends.

Pure functions of a `VehicleProfile`: the seconds and watt-hours of a leg of d metres (a
fixed-wing adds the turn onto it at its turn rate), of holding t seconds (a hover, or a
loiter for a fixed-wing), and whether what is left still brings the UAV home with the
reserve. `FlightEnergy` binds them to one grid and home cell.

A loiter is flown in whole circles, so a fixed-wing leaves a cell on the heading it came in
on; the turn onto the next leg is the change of heading (at most half a circle).
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from uavmon.errors import BadInput
from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.travel import LEG_TOL_M
from uavmon.model.vehicle import VehicleProfile

WH_PER_WS = 1.0 / 3600.0
SLACK_WH = 1e-9  # float slack in the reserve comparisons


def turn_s(profile: VehicleProfile, angle_rad: float) -> float:
    """Seconds to turn by `angle_rad` (none for a multirotor: it flies any heading)."""
    if not profile.fixed_wing or profile.turn_rate_deg_s is None:
        return 0.0
    return abs(angle_rad) / math.radians(profile.turn_rate_deg_s)


def cruise_wh(profile: VehicleProfile, seconds: float) -> float:
    """Energy of `seconds` of flight at cruise (turns included)."""
    return profile.cruise_w * seconds * WH_PER_WS


def hold_wh(profile: VehicleProfile, seconds: float) -> float:
    """Energy of holding `seconds` over a cluster head: a hover, or a fixed-wing's loiter."""
    return profile.hold_w * seconds * WH_PER_WS


def leg_s(profile: VehicleProfile, distance_m: float, speed_mps: float, turn_rad: float = 0.0) -> float:
    """Seconds in the air for a leg of `distance_m` at `speed_mps`, the turn onto it included."""
    return distance_m / speed_mps + turn_s(profile, turn_rad)


def whole_rounds(profile: VehicleProfile, distance_m: float, turn_rad: float, params: ModelParams) -> int:
    """Rounds a leg takes, as `model.travel.leg_rounds` counts them (at least one), the turn
    counted as the distance flown meanwhile."""
    flown_m = distance_m + params.speed_mps * turn_s(profile, turn_rad)
    return max(1, math.ceil((flown_m - LEG_TOL_M) / (params.speed_mps * params.round_s)))


def heading_change(heading: float | None, new_heading: float | None) -> float:
    """The turn between two headings (radians, within [0, pi]); none from the ground or a stay."""
    if heading is None or new_heading is None:
        return 0.0
    return abs(math.remainder(new_heading - heading, 2 * math.pi))


class FlightEnergy:
    """A profile's costs over one grid, with home at `home`: legs, holds and the way home."""

    def __init__(self, profile: VehicleProfile, grid: Grid, params: ModelParams, home: int) -> None:
        self.profile = profile
        self.grid = grid
        self.params = params
        self.home = home
        self.full_wh = profile.energy_wh
        self.reserve_wh = profile.reserve_wh

    @cached_property
    def _distances(self) -> list[list[float]]:
        return self.grid.distances.tolist()

    @cached_property
    def _centres(self) -> list[tuple[float, float]]:
        return [(float(x), float(y)) for x, y in self.grid.centres]

    def heading(self, cell: int, target: int) -> float | None:
        """The heading of the leg (None for a stay)."""
        if cell == target:
            return None
        (x0, y0), (x1, y1) = self._centres[cell], self._centres[target]
        return math.atan2(y1 - y0, x1 - x0)

    def leg(self, cell: int, target: int, heading: float | None) -> tuple[float, int, float | None]:
        """(seconds in the air, whole rounds, heading after it) of the leg cell -> target,
        flown from `heading` (None: just taken off, or after a stay that began there)."""
        new = self.heading(cell, target)
        turn = heading_change(heading, new)
        d = self._distances[cell][target]
        seconds = leg_s(self.profile, d, self.params.speed_mps, turn)
        rounds = whole_rounds(self.profile, d, turn, self.params)
        return min(seconds, rounds * self.params.round_s), rounds, heading if new is None else new

    def leg_wh(self, seconds_flying: float, seconds_holding: float) -> float:
        return cruise_wh(self.profile, seconds_flying) + hold_wh(self.profile, seconds_holding)

    def home_wh(self, cell: int) -> float:
        """The most the way home from `cell` can cost (a half-circle turn onto it included)."""
        d = self._distances[cell][self.home]
        turn = math.pi if d > 0 else 0.0
        return cruise_wh(self.profile, leg_s(self.profile, d, self.params.speed_mps, turn))

    def visit_cost(self, cell: int, target: int, heading: float | None) -> tuple[float, int, float | None]:
        """(energy, rounds, heading after) of flying to `target` and holding there until the
        round in which it arrives ends."""
        seconds, rounds, new_heading = self.leg(cell, target, heading)
        return self.leg_wh(seconds, rounds * self.params.round_s - seconds), rounds, new_heading

    def affordable(self, left_wh: float, cell: int, target: int, heading: float | None) -> bool:
        """Can the UAV visit `target` and still get home with the reserve?"""
        if not self.profile.limited:
            return True
        cost, _, _ = self.visit_cost(cell, target, heading)
        return left_wh - cost - self.home_wh(target) >= self.reserve_wh - SLACK_WH

    def check_reach(self, where: str = "--vehicle") -> None:
        """BadInput unless every cell can be visited on a full battery from home and back."""
        if not self.profile.limited:
            return
        need = np.array([self.visit_cost(self.home, c, None)[0] + self.home_wh(c)
                         for c in range(self.grid.n_cells)])
        spare = self.full_wh - self.reserve_wh
        worst = int(np.argmax(need))
        if need[worst] > spare + SLACK_WH:
            km = self._distances[self.home][worst] / 1000.0
            raise BadInput(
                f"{where} {self.profile.name}: cell {worst}, {km:.1f} km from home, is out of reach: "
                f"there, one round over it and back takes {need[worst]:.0f} Wh, the battery has "
                f"{spare:.0f} Wh above its {100 * self.profile.reserve:g} % reserve "
                f"(a smaller --area-km, or a vehicle with more endurance)")


def check_vehicle_fits(profile: VehicleProfile, params: ModelParams, where: str = "--vehicle") -> None:
    """BadInput when a fixed-wing cannot loiter inside a head's range at the scenario's speed."""
    if not profile.fixed_wing:
        return
    assert profile.loiter_radius_m is not None and profile.turn_rate_deg_s is not None
    if profile.loiter_radius_m > params.collect_range_m:
        raise BadInput(f"{where} {profile.name}: loiter_radius_m = {profile.loiter_radius_m:g} is outside "
                       f"the cluster heads' {params.collect_range_m:g} m range")
    tightest = params.speed_mps / math.radians(profile.turn_rate_deg_s)
    if profile.loiter_radius_m < tightest * (1 - 1e-9):
        raise BadInput(f"{where} {profile.name}: a {profile.loiter_radius_m:g} m loiter at "
                       f"{params.speed_mps:g} m/s needs more than turn_rate_deg_s = "
                       f"{profile.turn_rate_deg_s:g} "
                       f"(the tightest circle is {tightest:.0f} m)")


def check_vehicle(profile: VehicleProfile, params: ModelParams, home: int = 0,
                  where: str = "--vehicle") -> None:
    """Before any flight: the profile flies this network (loiter inside range, every cell in reach)."""
    check_vehicle_fits(profile, params, where)
    grid = Grid(params.rows, params.cols, params.area_w_m, params.area_h_m)
    FlightEnergy(profile, grid, params, home).check_reach(where)
