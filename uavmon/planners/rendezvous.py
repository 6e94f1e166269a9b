"""`rendezvous`: `harvest`, and be at a cell when its next sighting is due.

`harvest` values cells by event *rates*: a herd's cell is worth hovering over, a quiet one
coming back to now and then. But the paper's stay events are not a Poisson stream: an animal
that stays makes one sighting per Δt (`stay_phases`), so after one visit the planner knows
when the next is due, cell by cell. `rendezvous` plans as `harvest` does, and overrides it
whenever flying to a cell where sightings are due (or about to be: it then hovers until the
latest has surely come) collects VoI faster than the cell `harvest` picked is expected to
(its IR rate there, × `lead`). Between two of an animal's sightings the UAV is free to fetch
another's, and back in time. Every move, harvest's and its own, stops on the way at the
cells that cost at most a round more (`on_the_way`): their heads are emptied, and the stays
there found, for the time the leg takes anyway.

It reads only visits, the grid and the model's Δt, draws no random numbers, sweeps the
buffers at the end as `harvest` does (no overrides once the sweep is near), and remembers
across missions what `harvest` remembers (`--knowledge`). A hover it waits in, like one
`harvest` holds, is flown whatever the rounds bring: the simulator flies it in one step
(`HoversAhead`), and a flight that asks every round (`uavmon-fly`) flies the same.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.base import Visit
from uavmon.planners.harvest import HarvestPlanner, HarvestSettings
from uavmon.planners.knowledge import CellKnowledge
from uavmon.planners.on_the_way import StopsOnTheWay
from uavmon.planners.stay_phases import EARLY_S, Rendezvous, StayPhases


@dataclass(frozen=True)
class RendezvousSettings:
    """The rendezvous' own numbers (`harvest`'s are its defaults)."""

    lead: float = 1.0  # a rendezvous overrides harvest at a VoI rate this × the IR rate harvest flies to
    wait_max_min: float = 30.0  # the longest hover for a sighting not yet due
    lateness_min: float = 10.0  # a sighting may come this late (until enough are seen to learn it)
    stay_prior: float = 0.8  # the share of predicted sightings that come, before any is seen
    end_on_sighting: bool = False  # stop waiting once the sighting awaited came (not at its window's end)
    buffer_weight: float = 1.5  # harvest's choice is also worth this × what it expects buffered there, per s
    roll: bool = True  # a sighting not fetched in time is due again Δt later (the animal stayed)
    recheck_rounds: int = 10  # while sightings are due, harvest's hovers are held at most this many rounds
    pair_firsts: int = 0  # plan two rendezvous in a row from this many best first ones (0: one at a time)
    via_rounds: int = 1  # a move stops on the way where that costs this many rounds more at most (-1: never)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


class RendezvousPlanner:
    """`harvest`'s plans, overridden by rendezvous with predicted sightings."""

    name = "rendezvous"
    deterministic = True

    def __init__(self, params: ModelParams, settings: RendezvousSettings | None = None,
                 harvest: HarvestSettings | None = None) -> None:
        self.params = params
        self.settings = settings or RendezvousSettings()
        self.harvest = HarvestPlanner(params, harvest)
        self.overrides = 0

    # -- memory across missions: what harvest keeps ------------------------------------------
    def remember(self, knowledge: CellKnowledge) -> None:
        self.harvest.remember(knowledge)

    def knowledge(self) -> CellKnowledge:
        return self.harvest.knowledge()

    def prior(self) -> tuple[float, float]:
        return self.harvest.prior()

    # -- the planner seam ---------------------------------------------------------------------
    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        s, p = self.settings, self.params
        self.harvest.reset(grid, start, rng)
        self.phases = StayPhases(grid.n_cells, p.dt_stay_s, p.voi_b_per_min / 60.0,
                                 lateness_s=s.lateness_min * 60.0, stay_prior=s.stay_prior, roll=s.roll)
        self._legs = self.harvest.legs_s.tolist()
        self._on_way = StopsOnTheWay(self.harvest.legs_s)
        self._via_s = s.via_rounds * p.round_s if s.via_rounds >= 0 else -1.0
        self._wait_max_s = s.wait_max_min * 60.0
        self._target, self._until, self._awaits = start, -math.inf, -math.inf
        self._own_hover = False
        self._path: list[int] = []  # the rest of a move through cells on the way
        self._own_ahead = 0
        self.own_hovers_held = 0  # waits of its own flown in one step by the simulator (for tests)
        self.overrides = 0

    def set_mission_end(self, end_s: float) -> None:
        self.harvest.set_mission_end(end_s)

    def learn(self, visit: Visit) -> None:
        self.harvest.learn(visit)
        times = visit.event_times_s
        if len(times) or self.phases.due[visit.cell]:
            self.phases.observe(visit)
        if (self.settings.end_on_sighting and visit.cell == self._target and len(times)
                and float(times.max()) >= self._awaits - EARLY_S):
            self._until = -math.inf  # the sighting awaited has come: no need to hover on

    def decide(self, cell: int, now_s: float) -> int:
        h = self.harvest
        if h.holding > 0:
            # a round of harvest's held hover: flown as decided, whether the simulator flies
            # the hold in one step or a flight asks every round (the same flight either way)
            self._own_hover = False
            return h.decide(cell, now_s)
        if self._path:
            return self._path.pop(0)  # on the way: the stop is made, on to the next
        if cell == self._target and now_s < self._until:
            return self._hover_own(now_s)  # waiting for a sighting due here
        self._own_hover = False
        choice = h.decide(cell, now_s)
        if h.sweeping:
            return choice  # the final sweep is harvest's
        meet = self.phases.best(cell, now_s, self._legs, self.params.round_s, self._wait_max_s,
                                self.settings.pair_firsts)
        spare = self._via_s
        if meet is not None and meet.cell == choice:
            # taken up as harvest's own choice: there, its hover lasts until the sighting
            self._keep(meet)
            if choice == cell:
                h.drop_plan()
                return self._hover_own(now_s)
            spare = self._spare(meet, cell, now_s)
        elif meet is not None and self._beats(meet, choice, cell, now_s):
            h.drop_plan()  # harvest plans afresh after the rendezvous
            self.overrides += 1
            self._keep(meet)
            return self._on_the_way(cell, meet.cell, now_s, self._spare(meet, cell, now_s))
        elif meet is not None:
            self._cap_hold(cell, now_s)
        return choice if choice == cell else self._on_the_way(cell, choice, now_s, spare)

    def _hover_own(self, now_s: float) -> int:
        """Hover here until `_until`, whatever comes (each round decided with `end_on_sighting`)."""
        self._own_hover = True
        self._own_ahead = 0 if self.settings.end_on_sighting else self._rounds_before(now_s, self._until)
        return self._target

    def _beats(self, meet: Rendezvous, choice: int, cell: int, now_s: float) -> bool:
        """Does `meet` (at another cell) beat flying to harvest's `choice`?"""
        h = self.harvest
        expected = h.ir_rate(choice)
        if self.settings.buffer_weight > 0 and choice != cell:
            # what harvest expects to find buffered where it goes, per second of the leg there
            held = h.buffered(choice, now_s)
            expected = max(expected, self.settings.buffer_weight * held / self._legs[cell][choice])
        return meet.rate > self.settings.lead * expected

    def _spare(self, meet: Rendezvous, cell: int, now_s: float) -> float:
        """The time a move to `meet` may spend on stops on the way: `via_rounds`, or for a wait
        all the time before the sighting it waits for."""
        spare = self._via_s
        if meet.awaits_s > -math.inf and spare >= 0:
            spare = max(spare, meet.awaits_s - (now_s + self._legs[cell][meet.cell]))
        return spare

    def _on_the_way(self, cell: int, goal: int, now_s: float, spare_s: float) -> int:
        """The first leg of the move to `goal`, through the cells on the way (`on_the_way`);
        the rest is flown without deciding (`harvest` plans again at the goal)."""
        stops = self._on_way.stops(cell, goal, spare_s, lambda: self.harvest.buffered_all(now_s))
        if not stops:
            return goal
        self._path = [*stops[1:], goal]
        return stops[0]

    def _keep(self, meet: Rendezvous) -> None:
        """Hover at `meet`'s cell until its end (or the sighting it awaits, `end_on_sighting`)."""
        self._target, self._until, self._awaits = meet.cell, meet.end_s, meet.awaits_s

    def _cap_hold(self, cell: int, now_s: float) -> None:
        """While sightings are due, harvest's held hover ends after `recheck_rounds` and in time
        to leave for the next one; harvest then plans again. (Flying the rest of its hold
        without planning, only checking for a rendezvous, costs half the CPU and flies worse
        on the tuning set: 1.856 × MDP against 1.900.)"""
        h = self.harvest
        if h.holding <= 0 or not self.phases.cells_due:
            return
        rounds = self.settings.recheck_rounds - 1
        leave = self.phases.next_departure_s(cell, now_s, self._legs)
        if math.isfinite(leave):
            rounds = min(rounds, int((leave - now_s) // self.params.round_s) - 1)
        h.cap_hold(rounds)

    @property
    def plans(self) -> int:
        """How often harvest planned (for benchmarks)."""
        return self.harvest.plans

    def _rounds_before(self, now_s: float, end_s: float) -> int:
        """The decisions after the one at `now_s` that come before `end_s` (on the simulator's
        clock, k·round): a hover until `end_s` holds them whatever they bring."""
        round_s = self.params.round_s
        k = round(now_s / round_s)
        ahead = 0
        while (k + ahead + 1) * round_s < end_s:
            ahead += 1
        return ahead

    def take_hover(self) -> int:
        if self._own_hover:
            ahead, self._own_ahead = self._own_ahead, 0
            self.own_hovers_held += ahead > 0
            return ahead
        return self.harvest.take_hover()
