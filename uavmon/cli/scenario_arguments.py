"""The command-line options of a scenario, shared by `uavmon simulate`, `uavmon sweep` and `uavmon-fly`.

Options are registered as strings and validated by `uavmon.sim.scenario_options`, so each
error names the option and the value typed.
"""

from __future__ import annotations

import argparse

from uavmon.sim.scenario_options import DEFAULT_DATASET


def add_scenario_arguments(parser: argparse.ArgumentParser, many_datasets: bool = False) -> None:
    """The scenario options; `many_datasets` makes --dataset repeatable (a list, default [zebra])."""
    g = parser.add_argument_group("scenario")
    if many_datasets:
        g.add_argument("--dataset", action="append", metavar="NAME|PATH",
                       help="as for simulate; repeat it to sweep several datasets (default: zebra)")
    else:
        g.add_argument("--dataset", default=DEFAULT_DATASET, metavar="NAME|PATH",
                       help="zebra or tortoise (synthetic, optionally zebra:animals=N,days=D,interval=MIN), "
                            "or a Movebank CSV (default: %(default)s)")
    g.add_argument("--grid", default="4", metavar="N|RxC", help="cells per side, or rows x cols (default: 4)")
    g.add_argument("--epsilon", default="0.2", metavar="E",
                   help="MDP exploration probability in [0, 1] (default: 0.2)")
    g.add_argument("--gamma", default="0.9", metavar="G", help="MDP discount factor in [0, 1] (default: 0.9)")
    g.add_argument("--hours", default=None, metavar="H",
                   help="simulated span (default: 70 for zebra, 200 for tortoise, the whole track otherwise)")
    g.add_argument("--area-km", default="100", metavar="KM|WxH",
                   help="network side in km, or width x height (default: 100)")
    g.add_argument("--seed", default="0", metavar="S", help="seed of the synthetic tracks and of run k's "
                   "randomness, SeedSequence([S, k]) (default: 0)")
    g.add_argument("--align-starts", action="store_true", help="put every animal's first fix at t = 0")
    g.add_argument("--true-scale", action="store_true", help="keep the tracks' real size instead of fitting "
                   "their bounding box into the network")
    g.add_argument("--keep-aspect", action="store_true", help="fit the bounding box without stretching it")
    g.add_argument("--dt-stay", default="60", metavar="MIN",
                   help="an animal staying in a cell makes one event every MIN minutes (default: 60)")
    g.add_argument("--speed", default=None, metavar="M/S",
                   help="the UAV's cruise speed; legs take whole rounds at it (default: the paper's "
                        "1 km per 60-s round). A real copter flies slower (ArduCopter SITL tops out "
                        "near 11 m/s): plan a flight at a speed it keeps")
    g.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                   help="the aircraft and its battery: unlimited (the paper's, default), quad, fixed-wing, "
                        "or a TOML profile (see `uavmon vehicle show quad`); its speed unless --speed")
