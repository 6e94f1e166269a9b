"""Planners, one module each, behind `uavmon.planners.base.Planner`.

`make_planner(name, params)` builds one by name; `PLANNER_NAMES` lists those a user can pick.
"""

from __future__ import annotations

import importlib

from uavmon.errors import BadInput
from uavmon.model.params import ModelParams
from uavmon.planners.base import Planner, Visit

# name -> "module:Class"; modules are imported on demand so a new planner is one line here.
_REGISTRY: dict[str, str] = {
    "mdp": "uavmon.planners.mdp:MdpPlanner",
    "greedy": "uavmon.planners.greedy:GreedyPlanner",
    "greedy-stay": "uavmon.planners.greedy:GreedyStayPlanner",
    "tsp": "uavmon.planners.tsp:TspPlanner",
    "random": "uavmon.planners.random_planner:RandomPlanner",
    "freshness": "uavmon.planners.freshness:FreshnessPlanner",
    "harvest": "uavmon.planners.harvest:HarvestPlanner",
    "rendezvous": "uavmon.planners.rendezvous:RendezvousPlanner",
}

PAPER_PLANNERS: tuple[str, ...] = ("mdp", "greedy", "tsp", "random")


def planner_names() -> list[str]:
    return list(_REGISTRY)


def _planner_class(name: str) -> type:
    try:
        target = _REGISTRY[name]
    except KeyError:
        raise BadInput(f"--planner: unknown planner {name!r} (choose from {', '.join(_REGISTRY)})") from None
    module_name, class_name = target.split(":")
    return getattr(importlib.import_module(module_name), class_name)


def make_planner(name: str, params: ModelParams) -> Planner:
    """A fresh planner called `name`, configured from `params`."""
    return _planner_class(name)(params)


def planner_is_deterministic(name: str) -> bool:
    """Does the planner draw no random numbers (class attribute `deterministic = True`)? Runs
    of one scenario differ only by the Generator each planner is given, so such a planner
    flies the same flight in every run: it is flown once and that run stands for all."""
    return bool(getattr(_planner_class(name), "deterministic", False))


def parse_planner_list(text: str) -> list[str]:
    """`mdp,tsp`, `all` (the paper's four) or `all,freshness` to a list of known planner names."""
    names: list[str] = []
    for p in (p.strip() for p in text.split(",")):
        names += list(PAPER_PLANNERS) if p == "all" else [p] if p else []
    names = list(dict.fromkeys(names))
    if not names:
        raise BadInput("--planner: no planner given")
    for name in names:
        if name not in _REGISTRY:
            raise BadInput(f"--planner: unknown planner {name!r} (choose from {', '.join(_REGISTRY)})")
    return names


__all__ = ["PAPER_PLANNERS", "Planner", "Visit", "make_planner", "parse_planner_list",
           "planner_is_deterministic", "planner_names"]
