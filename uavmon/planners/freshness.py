"""`freshness`: fly where the freshest sightings are, learning each cell's event rate in flight.

The paper's Q-learning keeps one value per move; it cannot see that a cell's buffer refills
while the UAV is away, that a sighting loses half its value in 35 minutes (B = 0.02/min), or
that a cell three legs away may be worth the trip. This planner models exactly those:

- `rates.CellRates`: each cell's event rate from what its visits handed over (the complete
  history up to its last visit), recent history first, an optimistic prior for cells not yet
  seen (one animal staying there: one event per Δt);
- `rates.ExpectedBuffers`: the VoI each head is expected to hold now, ρ·(1 − e^(−B·τ))/B after
  a wait τ, and what hovering over it collects; plans also give a sighting a floor of
  `late_worth` (5 %) of its IR however late it comes, so no cell is left to wait for ever;
- `lookahead.Lookahead`: plans of up to three legs to any cells within a two-hour window,
  travel time included, scored on that VoI; it flies the first leg of the best and plans
  again on arrival (a hover is a one-round leg; a clear hover is kept a few rounds without
  planning again);
- `homing`: on a battery (`PlansOwnReturns`), when the next leg would eat into the reserve
  it flies home by the heads worth a stop, and after the swap flies the refused leg or its
  fresh plan's first leg, whichever gathers more per second;
- `sweep`: when told the mission's end (`set_mission_end`), it leaves in time to empty every
  buffer expected to hold events, quiet cells first and the busiest last, so that almost
  nothing is left uncollected when the mission ends.

It reads nothing but its `Visit`s, the grid and the model parameters, and draws no random
numbers: the same visits give the same flight.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from uavmon.model.energy import FlightEnergy
from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.travel import leg_rounds
from uavmon.planners.base import Visit
from uavmon.planners.final_sweep import FinalSweep, sweep_route
from uavmon.planners.homing import faster_first_leg, homeward_step
from uavmon.planners.lookahead import BufferModel, Lookahead
from uavmon.planners.rates import CellRates, ExpectedBuffers

HOUR_S = 3600.0


@dataclass(frozen=True)
class FreshnessSettings:
    """The planner's own numbers (chosen on synthetic data; see docs/results.md, "Beyond the paper")."""

    window_min: float = 120.0  # how far ahead a plan looks
    depth: int = 3  # legs per plan
    breadth: int = 12  # cells a leg may go to, besides the current one
    residual_weight: float = 0.5  # worth of VoI still buffered when the window ends
    late_worth: float = 0.05  # a sighting's worth however late it comes, as a share of its IR
    recent_tau_h: float = 6.0  # age at which a sighting's weight in the recent rate falls to 1/e
    recent_prior_h: float = 2.0  # exposure the long-run rate is worth in the recent estimate
    prior_animals: float = 1.0  # the unseen cell's prior: this many animals staying (per Δt)
    prior_exposure_h: float = 4.0  # how long that prior holds against an empty cell
    hover_hold_max: int = 10  # rounds a clear hover decision is kept without planning again
    sweep: bool = True  # end the mission with a sweep of the buffers (needs the mission end)
    sweep_min_events: float = 0.5  # a cell joins the sweep if it is expected to hold this many
    sweep_replan_min: float = 10.0  # how often the sweep route is rebuilt while hovering
    sweep_slack_legs: float = 2.0  # side legs of time the sweep keeps in hand
    sweep_busy_share: float = 0.9  # the busiest cells with this share of the events go last
    sweep_max_share: float = 0.25  # the sweep takes at most this share of the mission
    sweep_min_cover: float = 0.7  # no sweep if it would gather less of the waiting events

    def to_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


class FreshnessPlanner:
    """Receding-horizon VoI planning over learned cell rates, with a final sweep."""

    name = "freshness"
    deterministic = True  # draws no random numbers: one run stands for all of a scenario's runs

    def __init__(self, params: ModelParams, settings: FreshnessSettings | None = None) -> None:
        self.params = params
        self.settings = settings or FreshnessSettings()
        self._b_per_s = params.voi_b_per_min / 60.0

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        s, p = self.settings, self.params
        self.legs_s = leg_rounds(grid, p).astype(float) * p.round_s
        self.rates = CellRates(grid.n_cells, prior_rate_per_s=s.prior_animals / p.dt_stay_s,
                               prior_ir=p.initial_reward, prior_exposure_s=s.prior_exposure_h * HOUR_S,
                               recent_tau_s=s.recent_tau_h * HOUR_S, recent_prior_s=s.recent_prior_h * HOUR_S)
        self.lookahead = Lookahead(self.legs_s, s.depth, s.breadth, s.window_min * 60.0, s.residual_weight)
        self.mission_end_s: float | None = None
        self._sweep: FinalSweep | None = None  # once the mission end is known
        self._hold = 0  # rounds still to hover without planning again
        self._last_hover: tuple[int, float, float] | None = None  # (cell, time, margin)
        moves = self.legs_s[self.legs_s > p.round_s]
        self._side_leg_s = float(moves.min()) if moves.size else p.round_s

    def set_mission_end(self, end_s: float) -> None:
        self.mission_end_s = end_s
        if self.settings.sweep:
            s = self.settings
            self._sweep = FinalSweep(self.legs_s, end_s, s.sweep_replan_min * 60.0,
                                     s.sweep_slack_legs * self._side_leg_s, s.sweep_busy_share,
                                     longest_s=s.sweep_max_share * end_s, min_cover=s.sweep_min_cover)

    def learn(self, visit: Visit) -> None:
        self.rates.observe(visit)

    # -- on a battery (`PlansOwnReturns`) ----------------------------------------------------
    def set_vehicle(self, energy: FlightEnergy) -> None:
        self.energy = energy
        self._refused: int | None = None  # the leg the battery refused, for after the swap

    def decide_on_battery(self, cell: int, now_s: float, left_wh: float, heading: float | None) -> int:
        """The usual plan while the battery affords it; then home by the heads worth a stop;
        after the swap, the refused leg or a fresh plan, whichever gathers faster."""
        if self._refused is not None and left_wh >= self.energy.full_wh:
            refused, self._refused = self._refused, None
            step = self.decide(cell, now_s)
            choice = faster_first_leg(self.buffer_model(now_s), self.rates.last_visit_s, self.legs_s, cell,
                                      now_s, (refused, step))
            if choice != step:
                self._hold, self._last_hover = 0, None
            return choice
        step = self.decide(cell, now_s)
        if self.energy.affordable(left_wh, cell, step, heading):
            self._refused = None
            return step
        self._hold, self._last_hover = 0, None
        if self._refused is None:
            self._refused = step
        return homeward_step(self.energy, cell, now_s, left_wh, heading, self.buffer_model(now_s),
                             self.rates.last_visit_s, self._refused, self._b_per_s)

    def decide(self, cell: int, now_s: float) -> int:
        if self._hold > 0:
            self._hold -= 1
            return cell
        model = self.buffer_model(now_s)
        step, margin = self.lookahead.best_step(cell, now_s, self.rates.last_visit_s, model,
                                                self.mission_end_s)
        if self._sweep_is_near(now_s):
            assert self._sweep is not None
            instead = self._sweep.override(cell, now_s, step, self.sweep_targets)
            if instead is not None:
                self._last_hover = None
                return instead
            return step
        self._hold = self._hover_hold(cell, step, now_s, margin)
        return step

    def _hover_hold(self, cell: int, step: int, now_s: float, margin: float) -> int:
        """Rounds to keep hovering without planning again. Hovering is the best plan by
        `margin`; the margin shrinks as other buffers fill, at the rate seen since the last
        hover decision here. Holding for half the rounds it would take to vanish (at most
        `hover_hold_max`) leaves at worst a round or two late, at a fraction of the cost."""
        last = self._last_hover
        self._last_hover = (cell, now_s, margin) if step == cell else None
        if step != cell or last is None or last[0] != cell or self.settings.hover_hold_max == 0:
            return 0
        shrink_per_round = (last[2] - margin) / max(now_s - last[1], 1e-9) * self.params.round_s
        if shrink_per_round <= 0:
            return self.settings.hover_hold_max
        return int(min(self.settings.hover_hold_max, 0.5 * margin / shrink_per_round))

    # -- what the planner believes (the clairvoyant reference overrides these two) ----------
    def buffer_model(self, now_s: float) -> BufferModel:
        """The expected worth of every buffer, from the rates learned so far."""
        return ExpectedBuffers(self.rates.rates(now_s)[1], self._b_per_s, self.params.round_s,
                               self.settings.late_worth)

    def sweep_targets(self, now_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cells worth sweeping, every cell's event rate per second, the events each would
        hold by the mission's end): cells expected to hold at least `sweep_min_events` by
        the end if not visited again. Here the prior is fitted to the cells seen so far
        (`CellRates.pooled_prior`), not the optimistic one that sends the UAV to look."""
        end = now_s if self.mission_end_s is None else max(self.mission_end_s, now_s)
        prior = self.rates.pooled_prior()
        waiting = self.rates.expected_waiting(end, prior)
        events_per_s, _ = self.rates.rates(now_s, prior)
        return np.flatnonzero(waiting >= self.settings.sweep_min_events), events_per_s, waiting

    # -- the final sweep -------------------------------------------------------------------
    def sweep_route(self, now_s: float) -> list[int]:
        """The cells worth sweeping at `now_s`, in sweep order."""
        cells, rates, _ = self.sweep_targets(now_s)
        return sweep_route(cells.tolist(), rates, self.legs_s)

    def _sweep_is_near(self, now_s: float) -> bool:
        """Is the end within a generous estimate of the sweep's length (a side leg per cell
        to sweep, half as much again, plus two longest legs and a replanning interval)?"""
        if self._sweep is None:
            return False
        settings = self.settings
        to_sweep = len(self.sweep_targets(now_s)[0])
        near = (1.5 * to_sweep * self._side_leg_s + 2 * float(self.legs_s.max())
                + settings.sweep_replan_min * 60.0)
        return self._sweep.end_s - now_s <= near
