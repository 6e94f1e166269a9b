"""Seeded synthetic tracks, the embedded default data: plains zebras and leopard tortoises.

The paper's ZebraNet and Kalahari tortoise tracks cannot be redistributed, so these
generators stand in for them. They move like the species (from field knowledge, not fitted
to any dataset) and come out as `RawTracks` on WGS84 with real UTC timestamps, so they take
exactly the same projection path as a Movebank CSV.

Both are time-stepped over all animals at once (numpy arrays of n_animals per fix,
positions as complex numbers east + i*north), with random numbers drawn in blocks of
fixes; 1,000 zebras x 90 days of 10-min fixes (13 M fixes) take seconds and hold no
per-fix Python objects. Every fix carries GPS error (~4 m per axis), so a resting animal
still shows small steps. See `zebra` and `tortoise` for each species' model.
"""

from uavmon.traces.synthetic.common import GPS_ERROR_M
from uavmon.traces.synthetic.tortoises import TORTOISE_START_S, tortoise
from uavmon.traces.synthetic.zebras import ZEBRA_START_S, zebra

__all__ = ["GPS_ERROR_M", "TORTOISE_START_S", "ZEBRA_START_S", "tortoise", "zebra"]
