"""`--knowledge FILE`, shared by `uavmon simulate` and `uavmon-fly`: memory across missions.

The file is read when the command starts (none yet: the first mission starts from nothing)
and written, atomically, when it ends, with what the planner knows then: the remembered
missions plus this one (`planners.knowledge`). Only a planner that keeps knowledge can use
it, and only one planner per command (whose knowledge would the file hold otherwise?).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from uavmon.errors import BadInput
from uavmon.model.grid import Grid
from uavmon.planners.knowledge import CellKnowledge, KeepsKnowledge, NetworkId, load_knowledge, save_knowledge

OPTION = "--knowledge"


def add_knowledge_argument(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    parser.add_argument(OPTION, default=None, metavar="FILE",
                        help="memory across missions: start from the planner's knowledge in FILE (if it "
                             "exists) and write what it knows at the end (harvest only)")


def knowledge_path(args: argparse.Namespace, planners: list[str]) -> Path | None:
    """The checked file name, or None without the option."""
    from uavmon.atomic import check_output_file
    from uavmon.model.params import ModelParams
    from uavmon.planners import make_planner

    text = getattr(args, "knowledge", None)
    if text is None:
        return None
    if len(planners) != 1:
        raise BadInput(f"{OPTION}: give exactly one --planner (got {', '.join(planners)}); the file "
                       "holds one planner's knowledge")
    if not isinstance(make_planner(planners[0], ModelParams()), KeepsKnowledge):
        raise BadInput(f"{OPTION}: planner {planners[0]!r} keeps no knowledge across missions (harvest does)")
    return check_output_file(text, OPTION)


@dataclass
class Memory:
    """The file, the network it must match, and what it held when the command started."""

    path: Path
    network: NetworkId
    knowledge: CellKnowledge | None

    @classmethod
    def open(cls, path: Path, grid: Grid, origin: tuple[float, float] | None = None) -> Memory:
        network = NetworkId.of(grid, origin)
        return cls(path, network, load_knowledge(path, network, OPTION))

    def give(self, planner: object) -> None:
        """Let `planner` start from the remembered knowledge (if any)."""
        if self.knowledge is not None and isinstance(planner, KeepsKnowledge):
            planner.remember(self.knowledge)

    def keep(self, planner: object) -> None:
        """Write what `planner` knows now (atomically)."""
        if not isinstance(planner, KeepsKnowledge):
            return
        save_knowledge(self.path, planner.knowledge(), self.network, getattr(planner, "name", "?"),
                       planner.prior())
