"""The paper's model: value of information, initial rewards, the virtual grid, events.

Pure numpy, no I/O: everything else (simulator, planners, the flying loop) builds on it.
"""

from uavmon.model.events import EventTable, events_from_tracks
from uavmon.model.grid import ACTION_NAMES, Grid
from uavmon.model.params import ModelParams
from uavmon.model.tracks import Tracks
from uavmon.model.voi import credibility, initial_reward, voi

__all__ = [
    "ACTION_NAMES",
    "EventTable",
    "Grid",
    "ModelParams",
    "Tracks",
    "credibility",
    "events_from_tracks",
    "initial_reward",
    "voi",
]
