"""How much wall time a decision needs on the link the flight has, for its margin.

Why: the decision margin h (`schedule`) is a wall-time latency budget turned into vehicle
seconds. Its fixed part (`LATENCY_BUDGET_WALL_S`) covers hearing the head's offer, deciding
and a partial write on a clean link. On a lossy link a write loses frames, and each loss
costs a resend timeout, doubled on each loss in a row (`resend_timer`): at 200x a 20-ms
timeout is 4 s of flight, the whole margin, so a flight through 10 % loss came late to its
next cell after most writes that lost two frames. So the budget grows by the resend waits a
write needs all but once in a hundred, from the loss measured on the link before takeoff
(`link_quality.LossMeter`), and by the write's round trips if the link is slower than the
fixed part assumes. A clean, fast link keeps the fixed budget, so its flights are unchanged.
"""

from __future__ import annotations

import math

WRITE_FRAMES = 6  # a two-item partial write: opener, request, item, request, item, ACK
WRITE_ROUND_TRIPS = 3  # opener -> request, item -> request, item -> ACK
WRITE_MISS = 0.01  # a write may need more resends than budgeted once in this many
LOSSY = 0.005  # measured loss below this is a clean link (as `MissionProtocol.loss_note`)


def resends_needed(loss: float, frames: int = WRITE_FRAMES, miss: float = WRITE_MISS) -> int:
    """The fewest resends k such that a write of `frames` frames, each lost with probability
    `loss`, loses more than k frames with probability at most `miss`."""
    if loss <= 0.0:
        return 0
    p = min(loss, 0.99)
    more_than = 1.0
    for k in range(frames + 1):
        more_than -= math.comb(frames, k) * p ** k * (1.0 - p) ** (frames - k)
        if more_than <= miss:
            return k
    return frames


def decision_budget_wall_s(fixed_s: float, loss: float | None, srtt_s: float | None, rto_s: float) -> float:
    """Wall seconds a decision needs: `fixed_s`, or the write's round trips if more, plus the
    resend waits (the timeout `rto_s`, doubling) of the resends a lossy link needs."""
    lossy = loss if loss is not None and loss >= LOSSY else 0.0
    k = resends_needed(lossy)
    waits = rto_s * (2.0 ** k - 1.0)
    return max(fixed_s, WRITE_ROUND_TRIPS * (srtt_s or 0.0)) + waits
