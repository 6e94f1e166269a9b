"""One simulated clock for the whole vehicle, and timers that respect the network's pace.

The clock runs `speedup` times faster than the wall clock and drives `time_boot_ms`,
SYSTEM_TIME, kinematics and telemetry scheduling, so a 70-hour mission flies in minutes.

Timers that wait for the *other side of a link* (mission re-requests and transfer timeouts,
the GCS-loss failsafe, auto-disarm) also run on the simulated clock, but never expire sooner
than a wall-clock floor: a ground station's retries, heartbeats and round trips happen in wall
time, and a huge speedup must not make an otherwise healthy link look dead.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

# Unix time of the vehicle's boot is taken from the wall clock at start; the simulated Unix time
# then advances at the simulated rate (SYSTEM_TIME.time_unix_usec).


class SimClock:
    """Simulated seconds since boot: (wall - wall_at_boot) * speedup."""

    def __init__(self, speedup: float = 1.0, wall: Callable[[], float] = time.monotonic) -> None:
        if not speedup > 0:
            raise ValueError(f"speedup must be > 0, got {speedup}")
        self.speedup = float(speedup)
        self._wall = wall
        self._wall0 = wall()
        self.unix0 = time.time()
        self.held = False  # True: not booted yet, the simulated clock reads 0

    def rebase(self) -> None:
        """Boot now: simulated time starts again from 0 (a SITL that waited for its GCS)."""
        self._wall0 = self._wall()
        self.unix0 = time.time()
        self.held = False

    def wall(self) -> float:
        """Monotonic wall seconds (the base the simulated clock is derived from)."""
        return self._wall()

    def now(self) -> float:
        """Simulated seconds since boot."""
        if self.held:
            return 0.0
        return (self._wall() - self._wall0) * self.speedup

    def wall_of(self, sim_s: float) -> float:
        """The wall time at which the simulated clock reads `sim_s`."""
        return self._wall0 + sim_s / self.speedup

    def time_boot_ms(self, sim_s: float | None = None) -> int:
        """`time_boot_ms` as MAVLink carries it (uint32, wraps after ~49 simulated days)."""
        t = self.now() if sim_s is None else sim_s
        return int(t * 1000.0) & 0xFFFFFFFF

    def unix_usec(self, sim_s: float | None = None) -> int:
        t = self.now() if sim_s is None else sim_s
        return int((self.unix0 + t) * 1e6)


@dataclass
class Timer:
    """A deadline `duration_s` simulated seconds away, but at least `min(duration_s, floor_s)`
    wall seconds away (see the module docstring for why)."""

    clock: SimClock
    duration_s: float
    floor_s: float
    _sim_start: float = field(default=0.0, init=False)
    _wall_start: float = field(default=0.0, init=False)
    running: bool = field(default=False, init=False)

    def start(self) -> None:
        self._sim_start = self.clock.now()
        self._wall_start = self.clock.wall()
        self.running = True

    def stop(self) -> None:
        self.running = False

    def expired(self) -> bool:
        if not self.running:
            return False
        sim_ok = self.clock.now() - self._sim_start >= self.duration_s
        wall_ok = self.clock.wall() - self._wall_start >= min(self.duration_s, self.floor_s)
        return sim_ok and wall_ok

    def wall_due(self) -> float:
        """Wall time at which it expires (inf when not running), for the event loop's sleep."""
        if not self.running:
            return float("inf")
        by_sim = self._wall_start + self.duration_s / self.clock.speedup
        by_floor = self._wall_start + min(self.duration_s, self.floor_s)
        return max(by_sim, by_floor)
