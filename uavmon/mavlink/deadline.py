"""The one rule for time in the MAVLink layer: which clock each timeout runs on.

A vehicle may run faster than real time (the mock's ``--speedup``, SITL's speedup), so
there are two clocks and two kinds of timeout:

* **Vehicle behaviour** (takeoff reached, waypoint reached, readiness to arm, heartbeat
  loss, waiting between arming attempts) runs on *vehicle time*, the vehicle's own
  ``time_boot_ms`` (any message that carries it, SYSTEM_TIME included). Such a
  `Deadline(T, clock)` expires when **vehicle time advanced by T and at least a small wall
  floor passed** (so one burst of fast telemetry cannot end it instantly), **or when wall
  time advanced by T** — the fallback that still catches a dead vehicle, whose clock stops.
* **Protocol latency** (per-item mission timeouts, COMMAND_ACK waits) runs on *wall time*
  only: `Deadline(T)` with no clock. A radio link does not get faster when the vehicle's
  simulation does.

`VehicleClock` turns the stream of ``time_boot_ms`` values into a monotonic vehicle time:
small backwards steps (messages from different streams arriving out of order) are
ignored (at a high speedup a few milliseconds of wall time are seconds of vehicle time, so
"small" is 2 s or 50 ms of wall time at the measured speedup, whichever is more); a large one
is a reboot, counted in `reboots`, and vehicle time keeps counting on
from where it was. `continuous_ms` gives the same for a message's own time_boot_ms: the
vehicle's clock as if it had never rebooted (the silence across the reboot counted at the
speed measured before it), so anything scheduled on the vehicle's clock survives a reboot.
After a silence (`mark_loss`) a vehicle that kept running has advanced by about its measured
speedup times the gap; much less than that, or any step back, means it rebooted (a restarted
mock or SITL may even be ahead of its old time_boot_ms).
"""

from __future__ import annotations

import threading
import time

WALL_FLOOR_S = 0.2  # the least wall time any vehicle-time deadline takes
REBOOT_STEP_MS = 2000  # time_boot_ms going back by more than this is a reboot ...
REORDER_WALL_S = 0.05  # ... or by more than this much wall time at the measured speedup
RATE_MIN_SPAN_S = 0.3  # wall time needed before the vehicle's speedup counts as measured


def wall_now() -> float:
    """Monotonic wall-clock seconds (never jumps with NTP)."""
    return time.monotonic()


class VehicleClock:
    """Monotonic vehicle time in seconds, fed by the reader thread from time_boot_ms."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._elapsed_s = 0.0
        self._last_boot_ms: int | None = None
        self._last_update_wall: float | None = None
        self._after_loss = False
        self._rate_ref: tuple[float, int] | None = None
        self._offset_ms = 0.0  # continuous = time_boot_ms + offset (grows at each reboot)
        self.reboots = 0

    def mark_loss(self) -> None:
        """The vehicle went silent: the next time_boot_ms below the last one is a reboot,
        however small the step (at a high speedup, reordering alone can step back seconds)."""
        with self._lock:
            self._after_loss = True

    def update(self, time_boot_ms: int) -> None:
        """Record one time_boot_ms seen from the vehicle."""
        with self._lock:
            now = wall_now()
            last = self._last_boot_ms
            if last is None:
                self._rate_ref = (now, time_boot_ms)
            elif self._rebooted(last, time_boot_ms, now):
                self.reboots += 1
                gap_s = now - (self._last_update_wall or now)
                silent_ms = (self._rate_locked() or 1.0) * gap_s * 1000.0
                self._offset_ms = last + self._offset_ms + silent_ms - time_boot_ms
                self._rate_ref = (now, time_boot_ms)
            elif time_boot_ms >= last:
                self._elapsed_s += (time_boot_ms - last) / 1000.0
            else:
                time_boot_ms = last  # a little out of order: keep the latest
            self._last_boot_ms = time_boot_ms
            self._after_loss = False
            self._last_update_wall = now

    def _rebooted(self, last: int, time_boot_ms: int, now: float) -> bool:
        step_ms = max(REBOOT_STEP_MS, (self._rate_locked() or 1.0) * REORDER_WALL_S * 1000.0)
        if last - time_boot_ms > step_ms:
            return True
        if not self._after_loss:
            return False
        if time_boot_ms < last:
            return True
        # Back after a silence: a vehicle that kept running advanced about rate x gap; one
        # that rebooted started again from zero (and may still be ahead of where it was).
        rate = self._rate_locked() or 1.0  # unmeasured: assume no slower than real time
        gap = now - (self._last_update_wall or now)
        return (time_boot_ms - last) < 0.5 * rate * gap * 1000.0

    def _rate_locked(self) -> float | None:
        if self._rate_ref is None or self._last_update_wall is None or self._last_boot_ms is None:
            return None
        ref_wall, ref_ms = self._rate_ref
        span = self._last_update_wall - ref_wall
        if span < RATE_MIN_SPAN_S:
            return None
        return (self._last_boot_ms - ref_ms) / 1000.0 / span

    def rate(self) -> float | None:
        """Vehicle seconds per wall second so far (its speedup), None until measurable."""
        with self._lock:
            return self._rate_locked()

    def now_s(self) -> float:
        """Vehicle seconds elapsed since the first time_boot_ms we saw (monotonic)."""
        with self._lock:
            return self._elapsed_s

    @property
    def time_boot_ms(self) -> int | None:
        """The vehicle's latest time_boot_ms as it reported it (None before any)."""
        with self._lock:
            return self._last_boot_ms

    @property
    def boot_offset_ms(self) -> float:
        """What `continuous_ms` adds to a time_boot_ms of the current boot (0 before a reboot)."""
        with self._lock:
            return self._offset_ms

    def continuous_ms(self, time_boot_ms: float) -> float:
        """A time_boot_ms of the current boot on the reboot-free clock (see the module docstring)."""
        with self._lock:
            return time_boot_ms + self._offset_ms

    @property
    def continuous_boot_ms(self) -> float | None:
        """The latest time_boot_ms on the reboot-free clock (None before any)."""
        with self._lock:
            return None if self._last_boot_ms is None else self._last_boot_ms + self._offset_ms

    @property
    def seen(self) -> bool:
        return self._last_boot_ms is not None

    def wall_since_update(self) -> float | None:
        with self._lock:
            return None if self._last_update_wall is None else wall_now() - self._last_update_wall


class Deadline:
    """A timeout of `timeout_s` on vehicle time (with a clock) or on wall time (without)."""

    def __init__(self, timeout_s: float, clock: VehicleClock | None = None,
                 wall_floor_s: float = WALL_FLOOR_S) -> None:
        self.timeout_s = float(timeout_s)
        self.clock = clock
        self.wall_floor_s = min(wall_floor_s, self.timeout_s)
        self._start_wall = wall_now()
        self._start_vehicle = clock.now_s() if clock is not None else 0.0

    def restart(self) -> None:
        self._start_wall = wall_now()
        self._start_vehicle = self.clock.now_s() if self.clock is not None else 0.0

    def wall_elapsed(self) -> float:
        return wall_now() - self._start_wall

    def vehicle_elapsed(self) -> float | None:
        return None if self.clock is None else self.clock.now_s() - self._start_vehicle

    def expired(self) -> bool:
        wall = self.wall_elapsed()
        if wall >= self.timeout_s:
            return True
        vehicle = self.vehicle_elapsed()
        return vehicle is not None and vehicle >= self.timeout_s and wall >= self.wall_floor_s

    def wall_remaining(self) -> float:
        """Upper bound on the wall time left (the vehicle clock may end it sooner)."""
        return max(0.0, self.timeout_s - self.wall_elapsed())

    def describe(self) -> str:
        """How long we waited, in the clocks that count, for error messages."""
        wall = self.wall_elapsed()
        vehicle = self.vehicle_elapsed()
        if vehicle is None or not self.clock.seen or abs(vehicle - wall) < 0.05 * max(wall, 0.1):
            return f"{wall:.1f} s"
        return f"{vehicle:.1f} s vehicle time ({wall:.1f} s wall)"
