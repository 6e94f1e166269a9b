"""`uavmon vehicle`: the built-in vehicle profiles, and a profile as TOML to copy and edit.

    uavmon vehicle list
    uavmon vehicle show quad > my_quad.toml     # edit it, then: --vehicle my_quad.toml
"""

from __future__ import annotations

import argparse

from uavmon.model.vehicle import VehicleProfile


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("vehicle", help="list the vehicle profiles, or print one as TOML to edit",
                              description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="vehicle_command", metavar="ACTION", required=True)
    listing = sub.add_parser("list", help="the built-in profiles, one line each")
    listing.set_defaults(func=run_list)
    show = sub.add_parser("show", help="a profile (built-in or a TOML file) as commented TOML")
    show.add_argument("name", metavar="NAME|FILE")
    show.set_defaults(func=run_show)


def run_list(args: argparse.Namespace) -> int:
    from uavmon.model.vehicle import builtin, builtin_names

    for name in builtin_names():
        profile = builtin(name)
        assert profile is not None
        print(f"{name:12} {describe(profile)}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from uavmon.model.vehicle import profile_toml, vehicle_profile

    print(profile_toml(vehicle_profile(args.name, "vehicle show")), end="")
    return 0


def describe(profile: VehicleProfile) -> str:
    """One line: kind, speed, endurance, reserve, turnaround."""
    if not profile.limited:
        return "the paper's UAV: never lands, flies at the scenario's speed"
    speed = "the scenario's" if profile.cruise_speed_mps is None else f"{profile.cruise_speed_mps:.1f} m/s"
    text = (f"{profile.kind}, {speed}, {profile.cruise_minutes:.0f} min cruising / "
            f"{profile.hold_minutes:.0f} min holding, {100 * profile.reserve:g} % reserve, "
            f"{profile.turnaround_min:g} min turnaround")
    if profile.fixed_wing:
        text += f", {profile.loiter_radius_m:g} m loiter, {profile.turn_rate_deg_s:g} deg/s turns"
    return text
