"""The vehicle as the loop sees it: its clock, and the positions it reports.

`FlightClock` turns the vehicle's time_boot_ms into *flight seconds* (since the flight's
epoch) and estimates the vehicle's time now: the latest time_boot_ms seen plus the wall time
since, at the vehicle's measured speed (a sped-up vehicle's messages are milliseconds apart
in wall time but seconds apart in its own).

`PathRecorder` keeps every GLOBAL_POSITION_INT of the vehicle (in the network's ENU frame,
flight seconds): the reported path the metrics are computed from, and the arrival and
departure times the loop schedules its holds with. Each report is exact for its own
time_boot_ms, so a time between reports is extrapolated along the reported velocity.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from uavmon.geo.frame import LocalFrame
from uavmon.mavlink.link import Link

EXTRAPOLATE_WALL_MAX_S = 0.5  # never guess further than this past the last report
MOVING_MPS = 0.5


class FlightClock:
    """Flight seconds on the vehicle's clock (see the module docstring)."""

    def __init__(self, link: Link, speedup_hint: float | None = None) -> None:
        self._clock = link.clock
        self.speedup_hint = speedup_hint
        self.epoch_boot_ms: int | None = None

    def set_epoch(self, boot_ms: int) -> None:
        self.epoch_boot_ms = int(boot_ms)

    @property
    def speedup(self) -> float:
        return self._clock.rate() or self.speedup_hint or 1.0

    def boot_ms_now(self) -> float:
        """The vehicle's time_boot_ms now, estimated (0 before any report), on the clock that
        runs on across a reboot (`VehicleClock.continuous_ms`)."""
        last = self._clock.continuous_boot_ms
        if last is None:
            return 0.0
        since = min(self._clock.wall_since_update() or 0.0, EXTRAPOLATE_WALL_MAX_S)
        return last + since * self.speedup * 1000.0

    def to_flight_s(self, boot_ms: float) -> float:
        if self.epoch_boot_ms is None:
            raise RuntimeError("the flight's epoch is not set yet")
        return (boot_ms - self.epoch_boot_ms) / 1000.0

    def to_boot_ms(self, flight_s: float) -> float:
        if self.epoch_boot_ms is None:
            raise RuntimeError("the flight's epoch is not set yet")
        return self.epoch_boot_ms + flight_s * 1000.0

    def now_s(self) -> float:
        """Flight seconds now (estimated)."""
        return self.to_flight_s(self.boot_ms_now())

    def wall_for(self, vehicle_s: float) -> float:
        """About how many wall seconds `vehicle_s` of vehicle time take."""
        return max(0.0, vehicle_s) / self.speedup


class PathRecorder:
    """Every position report of the vehicle, kept for the metrics and the schedule."""

    def __init__(self, link: Link, frame: LocalFrame) -> None:
        self._link = link
        self._frame = frame
        self._lock = threading.Lock()
        self._boot_ms: list[int] = []
        self._lat: list[int] = []
        self._lon: list[int] = []
        self._vn: list[float] = []
        self._ve: list[float] = []
        link.add_listener(self._on_message, types=("GLOBAL_POSITION_INT",))

    def close(self) -> None:
        self._link.remove_listener(self._on_message)

    def _on_message(self, msg) -> None:
        if not self._link.from_vehicle(msg):
            return
        boot_ms = int(self._link.clock.continuous_ms(msg.time_boot_ms))  # the same clock across reboots
        with self._lock:
            if self._boot_ms and boot_ms <= self._boot_ms[-1]:
                return  # a duplicate or an out-of-order report adds nothing
            self._boot_ms.append(boot_ms)
            self._lat.append(int(msg.lat))
            self._lon.append(int(msg.lon))
            self._vn.append(msg.vx / 100.0)
            self._ve.append(msg.vy / 100.0)

    def __len__(self) -> int:
        with self._lock:
            return len(self._boot_ms)

    def since(self, boot_ms: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Reports at or after `boot_ms`: time_boot_ms, east, north, v_east, v_north."""
        with self._lock:
            start = int(np.searchsorted(np.asarray(self._boot_ms), boot_ms, side="left"))
            t = np.array(self._boot_ms[start:], dtype=float)
            lat = np.array(self._lat[start:], dtype=float) / 1e7
            lon = np.array(self._lon[start:], dtype=float) / 1e7
            vn = np.array(self._vn[start:])
            ve = np.array(self._ve[start:])
        if len(t) == 0:
            empty = np.zeros(0)
            return t, empty, empty, empty, empty
        east, north = self._frame.to_en(lat, lon)
        return t, np.asarray(east, dtype=float), np.asarray(north, dtype=float), ve, vn

    def arrival_ms(self, target_en: tuple[float, float], radius_m: float,
                   after_boot_ms: float) -> float | None:
        """When the vehicle came within `radius_m` of `target_en` after `after_boot_ms`: the
        first report inside, or earlier if the report before it, moving, was heading there."""
        t, e, n, ve, vn = self.since(after_boot_ms)
        if len(t) == 0:
            return None
        distance = np.hypot(e - target_en[0], n - target_en[1])
        inside = np.flatnonzero(distance <= radius_m)
        if len(inside) == 0:
            return None
        first = int(inside[0])
        if first == 0:
            return float(t[0])
        prev = first - 1
        speed = math.hypot(ve[prev], vn[prev])
        if speed < MOVING_MPS:
            return float(t[first])
        guess = t[prev] + 1000.0 * max(0.0, distance[prev] - radius_m) / speed
        return float(min(max(guess, t[prev]), t[first]))

    def flight_path(self, clock: FlightClock, horizon_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, east, north) of the reports within [0, horizon] flight seconds, for the metrics.

        It starts with the last report before the epoch, moved to t = 0: the vehicle was
        holding over the start cell then, and a first report after t = 0 may already be on
        the first leg."""
        with self._lock:
            before = int(np.searchsorted(np.asarray(self._boot_ms), clock.epoch_boot_ms, side="right")) - 1
            start_ms = self._boot_ms[before] if before >= 0 else clock.epoch_boot_ms
        t_ms, e, n, _, _ = self.since(start_ms)
        t = (t_ms - clock.epoch_boot_ms) / 1000.0
        keep = t <= horizon_s
        t, e, n = t[keep], e[keep], n[keep]
        if len(t):
            t[0] = max(t[0], 0.0) if before < 0 else 0.0
        return t, e, n
