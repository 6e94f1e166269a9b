"""Reply timeouts that follow the link's measured round trip, as TCP times its resends.

Why: a fixed wait before each resend is wrong twice. On a fast link (loopback to a mock or
to SITL, a wired companion computer) the answer comes within milliseconds, so a lost packet
costs the whole fixed wait: at a vehicle speedup of 200, 0.5 s of wall time is 100 s of
flight spent idle. On a slow radio whose round trip is near the fixed wait, it resends what
is merely late. So the wait is computed from the round trips the link actually shows, as
RFC 6298 does for TCP:

* each *sample* R is the wall time from a request to its matching answer; the first sets
  SRTT = R and RTTVAR = R / 2, later ones RTTVAR = 3/4 RTTVAR + 1/4 |SRTT - R| and
  SRTT = 7/8 SRTT + 1/8 R; the timeout is RTO = SRTT + 4 RTTVAR, at least `floor_s`;
* the ceiling is the caller's own timeout (`--item-timeout`, the command timeout: the fixed
  value of old), which also applies before any sample: a wait is never longer than it used
  to be, so a vehicle that does not answer at all fails a step no later than before;
* a timeout doubles the wait (`back_off`) until the next valid sample, up to the ceiling;
* Karn's rule: a request that was sent more than once gives no sample (its answer may be to
  either send), which `Exchange` enforces.

One `ResendTimer` serves one link (mission transfers and commands alike: the same radio), and
is thread-safe. How many resends a step may take is not decided here (`link_quality`).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from uavmon.mavlink.deadline import wall_now

ALPHA = 1.0 / 8.0  # RFC 6298's gain for SRTT
BETA = 1.0 / 4.0  # and for RTTVAR
K = 4.0  # RTO = SRTT + K * RTTVAR
FLOOR_S = 0.02  # the shortest wait: scheduling jitter on a loaded host exceeds a loopback RTT
CEILING_S = 60.0  # the most an RTO may say (RFC 6298's upper bound); each wait is also capped
MAX_BACKOFF_DOUBLINGS = 16  # enough to reach any ceiling from any floor


@dataclass(frozen=True)
class TimerState:
    """A snapshot, for reports and tests: what the estimator believes now."""

    srtt_s: float | None
    rttvar_s: float | None
    samples: int
    doublings: int


class ResendTimer:
    """RFC 6298 round-trip estimator and retransmission timeout for one link."""

    def __init__(self, floor_s: float = FLOOR_S, ceiling_s: float = CEILING_S) -> None:
        if not 0.0 < floor_s <= ceiling_s:
            raise ValueError(f"need 0 < floor ({floor_s}) <= ceiling ({ceiling_s})")
        self.floor_s = float(floor_s)
        self.ceiling_s = float(ceiling_s)
        self._lock = threading.Lock()
        self._srtt: float | None = None
        self._rttvar = 0.0
        self._samples = 0
        self._doublings = 0

    def sample(self, rtt_s: float) -> None:
        """One measured round trip (a request sent once, and its answer); ends any back-off."""
        rtt_s = max(0.0, float(rtt_s))
        with self._lock:
            if self._srtt is None:
                self._srtt = rtt_s
                self._rttvar = rtt_s / 2.0
            else:
                self._rttvar = (1.0 - BETA) * self._rttvar + BETA * abs(self._srtt - rtt_s)
                self._srtt = (1.0 - ALPHA) * self._srtt + ALPHA * rtt_s
            self._samples += 1
            self._doublings = 0

    def back_off(self) -> None:
        """A wait expired without an answer: wait twice as long until the next sample."""
        with self._lock:
            self._doublings = min(self._doublings + 1, MAX_BACKOFF_DOUBLINGS)

    def rto(self) -> float | None:
        """SRTT + 4 RTTVAR within [floor, ceiling], without back-off; None before any sample."""
        with self._lock:
            return self._rto_locked()

    def _rto_locked(self) -> float | None:
        if self._srtt is None:
            return None
        return min(self.ceiling_s, max(self.floor_s, self._srtt + K * self._rttvar))

    def timeout(self, first_s: float) -> float:
        """The wait for an answer now: the RTO doubled once per back-off since the last sample,
        at most `first_s` (the caller's fixed timeout, which is also the wait before any sample)."""
        with self._lock:
            base = self._rto_locked()
            if base is None:
                return first_s
            return min(first_s, base * 2.0 ** self._doublings)

    def state(self) -> TimerState:
        with self._lock:
            return TimerState(self._srtt, None if self._srtt is None else self._rttvar,
                              self._samples, self._doublings)


class Exchange:
    """One request and its resends, timed for the link's `ResendTimer` under Karn's rule."""

    def __init__(self, timer: ResendTimer) -> None:
        self.timer = timer
        self.sends = 0
        self._first_sent: float | None = None

    def sent(self) -> None:
        """The request goes out (again): called just before it is sent, so no round trip
        measured is shorter than the link's."""
        self.sends += 1
        if self._first_sent is None:
            self._first_sent = wall_now()

    def answered(self) -> float | None:
        """Its answer came: the round trip measured (and fed to the timer), or None when the
        request had been sent more than once (Karn) or not at all. Starts a new exchange."""
        rtt = None
        if self.sends == 1 and self._first_sent is not None:
            rtt = wall_now() - self._first_sent
            self.timer.sample(rtt)
        self.sends = 0
        self._first_sent = None
        return rtt
