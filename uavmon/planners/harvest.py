"""`harvest`: `freshness`'s idea — fly where the freshest sightings are, learning each cell's
rate from visits — at a cost a sweep can afford, and with memory across missions.

What changes against `freshness`, and why:
- **learning is nearly free** (`cheap_rates.CheapRates`): a hovering UAV is told of a visit
  every round, and most bring nothing; the rate sums are folded in with numpy only when
  the planner plans;
- **presence**: the events of the last 1.2 Δt before a visit say which animals were there
  (one event per Δt each), believed for about 3 h, so a hover ends soon after a herd leaves;
- **plans are closed forms over all cells at once** instead of an enumeration of plan
  patterns: over a window of `window_min`, (A) hover here; (B) fly to j and hover there;
  (C) fly to j and come back to hover here; (D) fly to j then k among the `breadth` best
  (B) targets and hover there. Each is scored, as in `lookahead`, by the VoI it collects
  plus `residual_weight` × the VoI still buffered at the window's end (`ExpectedBuffers`);
- **plans are reused**: a (C) or (D) plan's second leg is flown without planning again,
  and a hover is held as long as it stays the best plan when (A)-(C) are scored, in the
  same numpy calls, for up to `hover_hold_max` rounds ahead; so a 700-h run plans a
  thousand or two times rather than forty thousand;
- **the same final sweep** (`sweep.FinalSweep`) ends the mission, with every cell expected
  to hold `sweep_min_events` or more;
- **memory** (`knowledge.KeepsKnowledge`): the Gamma-Poisson evidence of earlier missions
  joins the prior at `reset`, discounted by `memory_keep` per mission.

It reads nothing but its `Visit`s, the grid and the model parameters, and draws no random
numbers: the same visits (and memory) give the same flight.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.model.travel import leg_rounds
from uavmon.planners.base import Visit
from uavmon.planners.cheap_rates import CheapRates
from uavmon.planners.final_sweep import FinalSweep
from uavmon.planners.knowledge import CellKnowledge

HOUR_S = 3600.0
REBASE_S = 200.0 * 3600.0  # e^(B·(l − t0)) stays far from overflow (B = 0.02/min: e^80)


@dataclass(frozen=True)
class HarvestSettings:
    """The planner's numbers (tuned on synthetic seeds 1-3, `tools/tune_freshness.py --planner harvest`)."""

    window_min: float = 120.0  # how far ahead a plan looks
    breadth: int = 5  # targets of a first leg that may be followed by a second one (D)
    residual_weight: float = 0.7  # worth of VoI still buffered when the window ends
    late_worth: float = 0.05  # a sighting's worth however late it comes, as a share of its IR
    recent_tau_h: float = 6.0
    recent_prior_h: float = 2.0
    prior_animals: float = 1.0  # the unseen cell's prior: this many animals staying (per Δt)
    prior_exposure_h: float = 4.0
    presence_window: float = 1.2  # in Δt: the events this long before a visit tell who is there (0: off)
    presence_tau_h: float = 3.0  # how long what a visit saw present is believed to stay
    hover_hold_max: int = 20  # rounds a hover may be held without planning again
    rate_refresh_min: float = 10.0  # rates are recomputed at least this often (or on new events)
    memory_keep: float = 1.0  # weight of a remembered mission's evidence, per mission (tools/memory_week.py)
    sweep: bool = True
    sweep_min_events: float = 0.5
    sweep_replan_min: float = 10.0
    sweep_slack_legs: float = 2.0
    sweep_busy_share: float = 0.9
    sweep_max_share: float = 0.25
    sweep_min_cover: float = 0.7
    sweep_check_rounds: int = 3  # near the end, a hover is planned again at least this often

    def to_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


class HarvestPlanner:
    """Closed-form receding-horizon VoI planning over cheaply learned rates."""

    name = "harvest"
    deterministic = True  # draws no random numbers: one run stands for all of a scenario's runs

    def __init__(self, params: ModelParams, settings: HarvestSettings | None = None) -> None:
        self.params = params
        self.settings = settings or HarvestSettings()
        self._b = params.voi_b_per_min / 60.0
        f = self.settings.late_worth
        x = self._b * params.round_s
        fresh = 1.0 if x == 0 else -math.expm1(-x) / x
        self._keep = (1.0 - f) * fresh + f  # VoI per IR-second collected while hovering
        self._memory: CellKnowledge | None = None
        b = self._b
        self._c_fresh = (1.0 - f) / b if b else 0.0
        self._minus_b, self._f = -b, f
        self._window_s = self.settings.window_min * 60.0
        self._refresh_s = self.settings.rate_refresh_min * 60.0

    # -- memory across missions -------------------------------------------------------------
    def remember(self, knowledge: CellKnowledge) -> None:
        self._memory = knowledge

    def knowledge(self) -> CellKnowledge:
        return self.rates.knowledge()

    def prior(self) -> tuple[float, float]:
        """(events per second, exposure seconds) of the optimistic prior."""
        s = self.settings
        return s.prior_animals / self.params.dt_stay_s, s.prior_exposure_h * HOUR_S

    # -- the planner seam -------------------------------------------------------------------
    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        s, p = self.settings, self.params
        n = grid.n_cells
        memory = self._memory
        if memory is not None and memory.n_cells != n:
            raise ValueError(f"knowledge is for {memory.n_cells} cells, the grid has {n}")
        rate, exposure = self.prior()
        self.rates = CheapRates(n, rate, p.initial_reward, exposure, s.recent_tau_h * HOUR_S,
                                s.recent_prior_h * HOUR_S,
                                None if memory is None else memory.discounted(s.memory_keep),
                                s.presence_window * p.dt_stay_s, s.presence_tau_h * HOUR_S)
        self.legs_s = leg_rounds(grid, p).astype(float) * p.round_s
        self.mission_end_s: float | None = None
        self._sweep: FinalSweep | None = None
        self._queue: list[int] = []  # legs of the current plan still to fly
        self._hold = 0
        steps = np.unique(np.geomspace(1, max(s.hover_hold_max, 1), 10).round().astype(np.int64))
        self._hold_steps = steps if s.hover_hold_max > 0 else steps[:0]
        self._ahead_s = np.concatenate([[0.0], self._hold_steps * p.round_s])
        self.planned_hold = 0
        self.plans = 0  # how often it planned (for benchmarks)
        self._rho: np.ndarray | None = None
        self._rho_at = 0.0
        self._t0 = 0.0
        self._decay_legs = np.exp(-self._b * self.legs_s)  # e^(−B·leg)
        # what the current cell gathers while the UAV flies to j and back, per unit IR rate
        self._refill_round_trip = self._held_for(1.0, 2.0 * self.legs_s)
        self._breadth = min(s.breadth, n - 1)
        self._diagonal = {k: np.eye(k, dtype=bool) for k in range(self._breadth + 1)}
        moves = self.legs_s[self.legs_s > p.round_s]
        self._side_leg_s = float(moves.min()) if moves.size else p.round_s
        self._near_bound_s = (1.5 * n * self._side_leg_s + 2 * float(self.legs_s.max())
                              + s.sweep_replan_min * 60.0)

    def set_mission_end(self, end_s: float) -> None:
        self.mission_end_s = end_s
        s = self.settings
        if s.sweep:
            self._sweep = FinalSweep(self.legs_s, end_s, s.sweep_replan_min * 60.0,
                                     s.sweep_slack_legs * self._side_leg_s, s.sweep_busy_share,
                                     longest_s=s.sweep_max_share * end_s, min_cover=s.sweep_min_cover)

    def learn(self, visit: Visit) -> None:
        self.rates.observe(visit)

    def decide(self, cell: int, now_s: float) -> int:
        if self._hold > 0:
            self._hold -= 1
            return cell
        sweep = self._sweep
        if sweep is not None and sweep.end_s - now_s <= self._near_bound_s and self._sweep_is_near(now_s):
            if self._queue:
                step, rest = self._queue[0], self._queue[1:]
            else:
                self.plans += 1
                plan = self.plan(cell, now_s)
                step, rest = plan[0], plan[1:]
            instead = sweep.override(cell, now_s, step, self.sweep_targets)
            if instead is not None:
                self._queue = []
                return instead
            self._queue = rest
            if step == cell:
                self._hold = self.settings.sweep_check_rounds - 1
            return step
        if self._queue:
            return self._queue.pop(0)
        self.plans += 1
        plan = self.plan(cell, now_s)
        step = plan[0]
        self._queue = plan[1:]
        if step == cell:
            self._hold = self.planned_hold
            if sweep is not None:  # wake up in time to watch for the sweep
                watch_from = sweep.end_s - self._near_bound_s
                self._hold = max(0, min(self._hold, int((watch_from - now_s) // self.params.round_s)))
        return step

    # -- planning ---------------------------------------------------------------------------
    def _refresh(self, now_s: float) -> None:
        """Bring the per-cell terms of `held` up to date. A head last emptied at l holds, at t,
        ρ·((1 − f)·(1 − e^(−B(t − l)))/B + f·(t − l)) = A + F·t − G·e^(−B(t − t0)) with
        A = ρ(C − f·l), F = ρ·f, G = ρ·C·e^(B(l − t0)) and C = (1 − f)/B: one set of
        vectors serves every plan's arrival times, so a plan costs a few dozen numpy calls."""
        rates = self.rates
        if self._rho is None or rates.has_news() or now_s - self._rho_at >= self._refresh_s:
            rho = rates.ir_rates(now_s)
            self._rho, self._rho_at = rho, now_s
            self._hover_rate = rho * self._keep
            self._f_rho = rho * self._f
            self._c_rho = rho * self._c_fresh
        else:
            rates.fold()
        if now_s - self._t0 > REBASE_S:
            self._t0 = now_s
        last = rates.last_visit_s
        self._a = self._c_rho - self._f_rho * last
        self._g = self._c_rho * np.exp(self._b * (last - self._t0))

    def _held_for(self, rho: np.ndarray | float, wait: np.ndarray | float) -> np.ndarray:
        """What heads at IR rate `rho` gather in `wait` (>= 0) seconds from empty."""
        return rho * (self._c_fresh - self._c_fresh * np.exp(-self._b * wait) + self._f * wait)

    def plan(self, cell: int, now_s: float) -> list[int]:
        """The legs of the best plan (one leg: the current cell for a hover); a hover's hold
        is left in `self.planned_hold`."""
        s = self.settings
        self._refresh(now_s)
        a, g, f_rho, rho, hover_rate = self._a, self._g, self._f_rho, self._rho, self._hover_rate
        assert rho is not None
        b, t0, rw, c = self._b, self._t0, s.residual_weight, cell
        legs_c = self.legs_s[c]
        # Row 0 is the decision now; the others the same choice HOLD steps ahead, for a hover
        # (the rates as now, the cell emptied every round meanwhile).
        ts = now_s + self._ahead_s
        ends = ts + self._window_s
        if self.mission_end_s is not None:
            ends = np.maximum(np.minimum(ends, self.mission_end_s), ts + self.params.round_s)
        untouched = a + f_rho * ends[:, None] - g * np.exp(-b * (ends - t0))[:, None]
        untouched[:, c] = 0.0  # hovering keeps it empty; flying away, it refills from ts
        others = untouched.sum(axis=1)
        rho_c, hover_c = float(rho[c]), float(hover_rate[c])
        refill_c = self._held_for(rho_c, ends - ts)
        stay = hover_c * (ends - ts) + rw * others
        arrive = ts[:, None] + legs_c
        at_j = a + f_rho * arrive - g * (np.exp(-b * (ts - t0))[:, None] * self._decay_legs[c])
        after = ends[:, None] - arrive
        common = at_j - rw * untouched + (rw * others)[:, None]
        go = common + hover_rate * after + (rw * refill_c)[:, None]
        late = after < 0
        go[late] = -np.inf
        back_after = after - legs_c  # legs are symmetric: the way back takes as long
        refill_j = self._held_for(rho, np.maximum(after, 0.0))
        round_trip = common + rho_c * self._refill_round_trip[c] + hover_c * back_after + rw * refill_j
        round_trip[back_after < 0] = -np.inf
        go[:, c] = round_trip[:, c] = -np.inf
        go_best, back_best = go.max(axis=1), round_trip.max(axis=1)

        go0 = go[0]
        best_go, best_back = int(go0.argmax()), int(round_trip[0].argmax())
        options = [(float(stay[0]), [c]), (float(go_best[0]), [best_go]),
                   (float(back_best[0]), [best_back, c])]
        k = self._breadth
        if k >= 2:
            top = np.argpartition(-go0, k - 1)[:k] if len(go0) > k else np.argsort(-go0)
            top = top[np.isfinite(go0[top])]
            if len(top) >= 2:
                end = float(ends[0])
                u0 = untouched[0]
                a2 = arrive[0, top][:, None] + self.legs_s[top][:, top]
                second = (a[top] + f_rho[top] * a2 - g[top] * np.exp(-b * (a2 - t0))
                          + hover_rate[top] * (end - a2) - rw * u0[top])
                first = (at_j[0, top] + rw * (refill_j[0, top] - u0[top]) + rw * (others[0] + refill_c[0]))
                two = first[:, None] + second
                two[(a2 > end) | self._diagonal[len(top)]] = -np.inf
                i, j = divmod(int(two.argmax()), len(top))
                options.append((float(two[i, j]), [int(top[i]), int(top[j])]))
        best = max(range(len(options)), key=lambda o: options[o][0])  # ties: the first (stay)
        self.planned_hold = 0
        if best == 0 and len(ts) > 1:
            beaten = (go_best[1:] > stay[1:]) | (back_best[1:] > stay[1:])
            first_beaten = int(beaten.argmax()) if beaten.any() else len(beaten)
            self.planned_hold = int(self._hold_steps[first_beaten - 1]) if first_beaten else 0
        return options[best][1]

    # -- the final sweep ----------------------------------------------------------------------
    def sweep_targets(self, now_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cells worth sweeping, every cell's event rate per second, the events each would
        hold by the end), counted with the prior fitted to the cells seen."""
        end = now_s if self.mission_end_s is None else max(self.mission_end_s, now_s)
        prior = self.rates.pooled_prior()
        waiting = self.rates.expected_waiting(end, prior)
        events_per_s, _ = self.rates.rates(now_s, prior)
        return np.flatnonzero(waiting >= self.settings.sweep_min_events), events_per_s, waiting

    def _sweep_is_near(self, now_s: float) -> bool:
        """Is the end within a generous estimate of the sweep's length (as `freshness`)?"""
        assert self._sweep is not None
        left = self._sweep.end_s - now_s
        to_sweep = len(self.sweep_targets(now_s)[0])
        near = (1.5 * to_sweep * self._side_leg_s + 2 * float(self.legs_s.max())
                + self.settings.sweep_replan_min * 60.0)
        return left <= near
