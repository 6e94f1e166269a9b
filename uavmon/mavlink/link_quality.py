"""How lossy the link is right now, and how many resends a transfer step may therefore take.

Why: a fixed resend budget (5, as MAVSDK and QGC use) is right for a clean link, where six
unanswered sends mean the vehicle is not answering. On a radio that loses 20 % of packets
each way a request/answer round trip fails 36 % of the time, so six failures in a row happen
to one item in 460: a 200-item download would fail a third of the time although the vehicle
answers. The budget should tell a silent vehicle from an unlucky link.

`LossMeter` measures the downlink from the MAVLink sequence numbers of the vehicle's own
frames (each sender numbers its frames 0..255 in turn; a gap is frames lost), over a sliding
window of about `WINDOW_FRAMES` frames. `resend_budget` turns that into the number of resends
after which bad luck alone would end a step with probability below `step_failure`, assuming
the uplink loses as much as the downlink, never fewer than the clean-link budget and never
more than a cap.
"""

from __future__ import annotations

import math
import threading

WINDOW_FRAMES = 1000  # frames the estimate looks back over (exponentially weighted)
MIN_FRAMES = 20  # fewer frames than this: no estimate yet, assume a clean link
BEHIND = 128  # a frame up to this far behind the newest is late or a duplicate, not a wrap


class LossMeter:
    """Downlink frame loss from one sender's sequence numbers (thread-safe)."""

    def __init__(self, window_frames: int = WINDOW_FRAMES) -> None:
        self._keep = 1.0 - 1.0 / window_frames
        self._lock = threading.Lock()
        self._last_seq: int | None = None
        self._seen: set[int] = set()  # the sequence numbers received among the last BEHIND
        self._expected = 0.0
        self._lost = 0.0
        self.frames = 0
        self.lost_total = 0

    def update(self, seq: int) -> None:
        """One frame from the sender arrived with MAVLink sequence number `seq`."""
        with self._lock:
            self.frames += 1
            last = self._last_seq
            if last is None:
                self._last_seq = seq
                self._seen = {seq}
                self._add(1, 0)
                return
            gap = (seq - last - 1) % 256
            if gap >= 256 - BEHIND:
                if seq not in self._seen:  # late: it was counted as lost when the gap opened
                    self._seen.add(seq)
                    self._lost = max(0.0, self._lost - 1.0)
                    self.lost_total -= 1
                return  # else a duplicate
            for newer in range(last + 1, last + gap + 2):  # the window slides by gap + 1
                self._seen.discard((newer - BEHIND) % 256)
            self._seen.add(seq)
            self._last_seq = seq
            self.lost_total += gap
            self._add(gap + 1, gap)

    def restart(self) -> None:
        """Forget the history (after an outage, which says nothing about the link's loss)."""
        with self._lock:
            self._last_seq = None
            self._seen = set()
            self._expected = self._lost = 0.0
            self.frames = 0

    def _add(self, expected: int, lost: int) -> None:
        decay = self._keep ** expected
        self._expected = self._expected * decay + expected
        self._lost = self._lost * decay + lost

    def loss(self) -> float | None:
        """The fraction of frames lost lately, or None before `MIN_FRAMES` were expected."""
        with self._lock:
            if self.frames < MIN_FRAMES or self._expected <= 0:
                return None
            return min(1.0, self._lost / self._expected)


def resend_budget(base: int, cap: int, loss: float | None, step_failure: float) -> int:
    """Resends a step may take: `base` on a clean link, more when the link loses packets."""
    if not loss or loss <= 0:
        return base
    round_trip_fails = 1.0 - (1.0 - min(loss, 0.99)) ** 2
    sends = math.ceil(math.log(step_failure) / math.log(round_trip_fails))
    return max(base, min(cap, sends - 1))
