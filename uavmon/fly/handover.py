"""What the loop needs from a source of cluster-head handovers, and nothing more.

On a real aircraft this is the companion computer's radio: when the UAV is within range of a
cluster head, the head sends what it has buffered. In simulation it is `sitl_mock`'s
cluster heads, which watch the vehicle's own telemetry. Either way the loop sees `Handover`s
through this interface and never knows which.

Times are *flight seconds*: seconds of vehicle time (``time_boot_ms``) since the flight's
epoch, the instant the loop calls t = 0 (the trace's t = 0 for a simulated network).

The exchange is acknowledged, as a real store-and-forward radio protocol is: a head offers
every event it holds up to the moment of its offer, and forgets only what the UAV
acknowledges. So nothing is lost when an offer is missed, and nothing is counted twice when
an offer is repeated; the loop acknowledges exactly what one visit collects (the model's rule:
a visit takes what the head buffered up to its round's end), and whatever a head offers at
other times (passing over it, after the round ended) stays in its buffer for a later visit.

Every event has an id, `(cell, index)`: its place in its head's buffer (sorted by time). The
heads report which ids they handed over (acknowledged) and the loop counts each id once, so
the two sets can be compared: none lost, none counted twice, whatever the link did.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Handover:
    """One offer from the head of `cell`, triggered by a position report at `at_s`.

    `event_times_s` (sorted) and `event_irs` are every unacknowledged event of that head
    that happened at or before `at_s`; `at_boot_ms` is the report's own time_boot_ms;
    `first_index` is the index of the first of them in the head's buffer (their ids are
    `(cell, first_index + k)`).
    """

    cell: int
    at_s: float
    at_boot_ms: int
    event_times_s: np.ndarray
    event_irs: np.ndarray
    first_index: int = 0

    def up_to(self, cutoff_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The offered events that happened at or before `cutoff_s`."""
        n = self.count_up_to(cutoff_s)
        return self.event_times_s[:n], self.event_irs[:n]

    def count_up_to(self, cutoff_s: float) -> int:
        return int(np.searchsorted(self.event_times_s, cutoff_s, side="right"))


EventId = tuple[int, int]  # (cell, index in that cell's buffer)


def id_ranges(ids) -> dict[int, list[list[int]]]:
    """Event ids as `{cell: [[first, end), ...]}`, merged: a compact form for JSON and tests."""
    by_cell: dict[int, list[int]] = {}
    for cell, index in ids:
        by_cell.setdefault(int(cell), []).append(int(index))
    ranges: dict[int, list[list[int]]] = {}
    for cell in sorted(by_cell):
        runs: list[list[int]] = []
        for index in sorted(set(by_cell[cell])):
            if runs and runs[-1][1] == index:
                runs[-1][1] = index + 1
            else:
                runs.append([index, index + 1])
        ranges[cell] = runs
    return ranges


HandoverCallback = Callable[[Handover], None]


@runtime_checkable
class HandoverSource(Protocol):
    """A network of cluster heads, as the loop sees it."""

    def start(self, epoch_boot_ms: int, on_handover: HandoverCallback) -> None:
        """Begin a flight whose t = 0 is the vehicle's `epoch_boot_ms`; offers go to
        `on_handover` (called from any thread; it must be quick). A simulated network
        also restarts its trace here."""

    def acknowledge(self, cell: int, upto_s: float) -> None:
        """The UAV took every event of `cell`'s head up to `upto_s`: the head drops them."""

    def stop(self) -> None:
        """End the flight: no more offers."""

    def suspend(self) -> None:
        """The vehicle was lost: make no offers until `resume`."""

    def resume(self, boot_offset_ms: float) -> None:
        """The vehicle is back: a report's time_boot_ms plus `boot_offset_ms` is on the
        flight's clock (the vehicle may have rebooted and started its clock again)."""

    def handed_over(self) -> set[EventId]:
        """The ids of every event the UAV acknowledged in this flight."""
