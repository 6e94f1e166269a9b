"""Recorded tracks -> the network frame: the paper's bounding-box fit, or true metres.

1. Local ENU metres through `uavmon.geo.LocalFrame`, centred on the centre of the tracks'
   latitude/longitude bounding box (a box across the antimeridian is handled).
2. The ENU bounding box of all fixes is placed on the network area (W x H, centred on the
   network origin):
   - default (the paper): each axis is scaled on its own so the box fills the area, its
     west/east edges on x = ±W/2 and its south/north edges on y = ±H/2 (shapes stretch when
     the box's aspect differs from the area's);
   - ``keep_aspect``: one scale for both axes, the larger side fitted, the other centred;
   - ``true_scale``: real metres, the box centred on the network centre (fixes outside the
     area then make no events).
   An axis with no extent (one fix, or all fixes on one meridian) sits on the centre line.
3. Time: t = 0 at the earliest fix of all, or with ``align_starts`` at each animal's own
   first fix (tracks recorded in different months then share one simulation clock).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavmon.errors import BadInput
from uavmon.geo import LocalFrame
from uavmon.model.tracks import Tracks
from uavmon.traces.raw import RawTracks

# Below this extent (metres) an axis counts as having none: fitting it would divide by ~0.
_NO_EXTENT_M = 1e-6
_CHUNK_FIXES = 250_000


@dataclass(frozen=True)
class BoxFit:
    """How ENU metres of the tracks map onto the network: x_net = (e - centre_e) * scale_e."""

    centre_e_m: float
    centre_n_m: float
    scale_e: float  # network metres per track metre (1.0 for true scale)
    scale_n: float
    half_w_m: float  # fitted coordinates are clipped to ±half (float rounding only)
    half_h_m: float

    def apply(self, east: np.ndarray, north: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Network x, y of ENU points; works in place on the given arrays."""
        for values, centre, scale, half in ((east, self.centre_e_m, self.scale_e, self.half_w_m),
                                            (north, self.centre_n_m, self.scale_n, self.half_h_m)):
            values -= centre
            values *= scale
            np.clip(values, -half, half, out=values)
        return east, north


def bbox_centre(lat_deg: np.ndarray, lon_deg: np.ndarray) -> tuple[float, float]:
    """Centre of the latitude/longitude bounding box, taking the narrower way round in longitude."""
    lat_c = (float(lat_deg.min()) + float(lat_deg.max())) / 2
    lon_min, lon_max = float(lon_deg.min()), float(lon_deg.max())
    wrapped = np.mod(lon_deg, 360.0)
    w_min, w_max = float(wrapped.min()), float(wrapped.max())
    if w_max - w_min < lon_max - lon_min:  # the tracks straddle the antimeridian
        lon_c = (w_min + w_max) / 2
        lon_c = lon_c - 360.0 if lon_c > 180.0 else lon_c
    else:
        lon_c = (lon_min + lon_max) / 2
    return lat_c, lon_c


def local_metres(raw: RawTracks) -> tuple[np.ndarray, np.ndarray]:
    """East/north metres of every fix in a frame centred on the tracks' bounding box.

    Converted in chunks written into the result, so 13 M fixes need no more temporary
    memory than a few megabytes.
    """
    frame = LocalFrame(*bbox_centre(raw.lat_deg, raw.lon_deg))
    east, north = np.empty(raw.n_fixes), np.empty(raw.n_fixes)
    for lo in range(0, raw.n_fixes, _CHUNK_FIXES):
        hi = lo + _CHUNK_FIXES
        east[lo:hi], north[lo:hi] = frame.to_en(raw.lat_deg[lo:hi], raw.lon_deg[lo:hi])
    return east, north


def fit_box(east: np.ndarray, north: np.ndarray, area_w_m: float, area_h_m: float, *,
            true_scale: bool = False, keep_aspect: bool = False) -> BoxFit:
    """The mapping of the points' bounding box onto a W x H area (see the module docstring)."""
    e_min, e_max = float(east.min()), float(east.max())
    n_min, n_max = float(north.min()), float(north.max())
    centre_e, centre_n = (e_min + e_max) / 2, (n_min + n_max) / 2
    if true_scale:
        return BoxFit(centre_e, centre_n, 1.0, 1.0, np.inf, np.inf)
    span_e, span_n = e_max - e_min, n_max - n_min
    scale_e = area_w_m / span_e if span_e > _NO_EXTENT_M else 0.0
    scale_n = area_h_m / span_n if span_n > _NO_EXTENT_M else 0.0
    if keep_aspect:
        fitted = [s for s in (scale_e, scale_n) if s > 0.0]
        scale_e = scale_n = min(fitted) if fitted else 0.0
    return BoxFit(centre_e, centre_n, scale_e, scale_n, area_w_m / 2, area_h_m / 2)


def project(raw: RawTracks, area_w_m: float, area_h_m: float, *, true_scale: bool = False,
            align_starts: bool = False, keep_aspect: bool = False) -> Tracks:
    """`raw` in the network frame and on the simulation clock, as `uavmon.model.Tracks`."""
    if raw.n_fixes == 0:
        raise BadInput(f"{raw.source or 'tracks'}: no fixes to place in the network")
    if not (area_w_m > 0 and area_h_m > 0 and np.isfinite(area_w_m) and np.isfinite(area_h_m)):
        raise BadInput(f"network area must be positive, got {area_w_m:g} x {area_h_m:g} m")
    east, north = local_metres(raw)
    fit = fit_box(east, north, area_w_m, area_h_m, true_scale=true_scale, keep_aspect=keep_aspect)
    x, y = fit.apply(east, north)
    return Tracks(raw.animal, simulation_clock(raw, align_starts), x, y, list(raw.names), raw.source,
                  dict(raw.skipped))


def simulation_clock(raw: RawTracks, align_starts: bool = False) -> np.ndarray:
    """Seconds since the earliest fix of all, or since each animal's own first fix."""
    if align_starts:
        return raw.time_s - raw.first_fix_times()[raw.animal]
    return raw.time_s - raw.time_s.min()
