"""When each cell's next sighting is due: the paper's stay events are periodic.

An animal that stays in a cell makes one event per Δt (`model.events`: at its first fix in
each window [entry + kΔt, entry + (k+1)Δt)). So every sighting a visit hands over, at t, says
"the next one from this animal, if it stays, comes at t + Δt, a little later if its fixes
are sparse". A planner that knows that can leave a cell between two sightings and be back
when the next is due, where a planner that learns only rates must either hover through the
gap or come back at random.

`StayPhases` keeps these predictions per cell, from visits only:
- a sighting at t matches the prediction it fulfils (within the lateness window) and makes
  the next one, at t + Δt, carrying its initial reward;
- a prediction whose window has passed at a visit that did not bring it is dropped (the
  animal left, or stopped reporting);
- the share of predictions fulfilled (`stay_share`) and the lateness of the fulfilled ones
  (`lateness_s`, an upper quantile) are learned as it goes;
- with `roll`, a prediction not fetched in time goes on: if the animal stayed, its sighting
  waits in the buffer and the next is due Δt later, each window believed `stay_share` less.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from uavmon.planners.base import Visit

EARLY_S = 60.0  # a sighting this much before its prediction still fulfils it (round alignment)
LATENESS_QUANTILE = 0.9
LATENESS_MIN_S = 120.0
LATENESS_MAX_S = 1800.0


class Rendezvous(NamedTuple):
    """Fly to `cell` and hover there until `end_s` (or until the sighting due at `awaits_s`
    has come; -inf: none awaited): worth `value` VoI, `rate` VoI per second."""

    cell: int
    end_s: float
    value: float
    rate: float
    awaits_s: float = -math.inf


class StayPhases:
    """Predicted next sightings per cell (time, initial reward), learned from visits."""

    def __init__(self, n_cells: int, dt_stay_s: float, b_per_s: float, lateness_s: float = 600.0,
                 stay_prior: float = 0.8, prior_weight: float = 4.0, roll: bool = False) -> None:
        self.dt_stay_s = dt_stay_s
        self.roll = roll  # a prediction not fetched in time goes on: if the animal stayed, due again Δt later
        self.b = b_per_s
        self.lateness_s = lateness_s
        self.due: list[list[tuple[float, float]]] = [[] for _ in range(n_cells)]
        self.cells_due: set[int] = set()
        self._kept = prior_weight * stay_prior
        self._made = prior_weight
        self._late: list[float] = []

    @property
    def stay_share(self) -> float:
        """Share of predictions that came true (with a prior): how often an animal stays."""
        return self._kept / self._made

    def observe(self, visit: Visit) -> None:
        cell = visit.cell
        due = self.due[cell]
        if len(visit.event_times_s):
            for t, ir in sorted(zip(visit.event_times_s.tolist(), visit.event_irs.tolist(), strict=True)):
                self._fulfil(due, t)
                due.append((t + self.dt_stay_s, ir))
            self._learn_lateness()
        if due:
            self._drop_missed(cell, visit.arrival_s)

    def _fulfil(self, due: list[tuple[float, float]], t: float) -> None:
        for i, (t_due, _) in enumerate(due):
            if t_due - EARLY_S <= t <= t_due + self.lateness_s + EARLY_S:
                del due[i]
                self._kept += 1.0
                self._made += 1.0
                self._late.append(t - t_due)
                return

    def _drop_missed(self, cell: int, now_s: float) -> None:
        due = self.due[cell]
        kept = [d for d in due if d[0] + self.lateness_s + EARLY_S >= now_s]
        self._made += len(due) - len(kept)
        self.due[cell] = kept
        if kept:
            self.cells_due.add(cell)
        else:
            self.cells_due.discard(cell)

    def _learn_lateness(self) -> None:
        late = self._late
        if len(late) >= 5 and len(late) % 5 == 0:
            ordered = sorted(late[-200:])
            q = ordered[int(LATENESS_QUANTILE * (len(ordered) - 1))]
            self.lateness_s = min(LATENESS_MAX_S, max(LATENESS_MIN_S, q + EARLY_S))

    def next_departure_s(self, cell: int, now_s: float, legs_s: list[list[float]]) -> float:
        """The latest time to leave `cell` and still be on time for the next sighting not yet
        due that can still be met on time (inf if none). A rendezvous is worth most per second
        at its departure; those already due, or too near to reach on time, only lose worth as
        time passes: one that does not pay now will not pay later either (the rates the same)."""
        out = math.inf
        row = legs_s[cell]
        for j in self.cells_due:
            leg = row[j]
            for t, _ in self.due[j]:
                if self.roll and t <= now_s:
                    t += (1 + (now_s - t) // self.dt_stay_s) * self.dt_stay_s
                if now_s <= t - leg < out:
                    out = t - leg
        return out

    def options(self, cell: int, now_s: float, legs_s: list[list[float]], round_s: float,
                wait_max_s: float, skip: tuple[int, float] | None = None) -> list[Rendezvous]:
        """Every rendezvous from `cell` at `now_s`: fly to a cell and collect what is due there
        by the arrival (decayed by how late it is), or hover on after it until a predicted
        sighting up to `wait_max_s` later has surely come. `skip` = (cell, t): that cell's
        sightings due by t are taken already (by an earlier rendezvous of the same plan)."""
        q, b, late, dt = self.stay_share, self.b, self.lateness_s, self.dt_stay_s
        out: list[Rendezvous] = []
        for j in self.cells_due:
            arrive = now_s + (legs_s[cell][j] if j != cell else round_s)
            taken = skip[1] if skip is not None and skip[0] == j else -math.inf
            collected = 0.0
            later: list[tuple[float, float]] = []
            for t_due, ir in self.due[j]:
                if t_due <= taken:
                    continue
                if t_due <= arrive and self.roll:
                    k = int((arrive - t_due) // dt)
                    for i in range(max(0, k - 2), k + 1):
                        lag = max(0.0, arrive - t_due - i * dt - late / 2)
                        collected += q ** (i + 1) * ir * math.exp(-b * lag)
                    if t_due + (k + 1) * dt <= arrive + wait_max_s:
                        later.append((t_due + (k + 1) * dt, ir * q ** (k + 1)))
                elif t_due <= arrive:
                    collected += q * ir * math.exp(-b * max(0.0, arrive - t_due - late / 2))
                elif t_due <= arrive + wait_max_s:
                    later.append((t_due, ir))
            if collected > 0:
                out.append(Rendezvous(j, arrive, collected, collected / (arrive - now_s)))
            for t_due, ir in sorted(later):
                collected += q * ir
                end = t_due + late
                out.append(Rendezvous(j, end, collected, collected / (end - now_s), t_due))
        return out

    def best(self, cell: int, now_s: float, legs_s: list[list[float]], round_s: float,
             wait_max_s: float, first_of: int = 5) -> Rendezvous | None:
        """The first of the two rendezvous in a row with the highest VoI rate (the `first_of`
        best single ones tried first): one at a time, a UAV that is late by a leg at one cell
        stays late at every cell after it, where two in a row see that waiting once puts it
        on time for good. Its `rate` is the pair's."""
        options = self.options(cell, now_s, legs_s, round_s, wait_max_s)
        if first_of <= 0:
            return max(options, key=lambda r: r.rate, default=None)
        firsts = sorted(options, key=lambda r: -r.rate)
        best: Rendezvous | None = None
        for r in firsts[:first_of]:
            taken = r.awaits_s if r.awaits_s > -math.inf else r.end_s
            seconds = self.options(r.cell, r.end_s, legs_s, round_s, wait_max_s, skip=(r.cell, taken))
            value, end = r.value, r.end_s
            if seconds:
                second = max(seconds, key=lambda x: (r.value + x.value) / (x.end_s - now_s))
                value, end = value + second.value, second.end_s
            rate = value / (end - now_s)
            if best is None or rate > best.rate:
                best = r._replace(rate=rate)
        return best
