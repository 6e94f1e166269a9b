"""`harvest`: `freshness`'s idea — fly where the freshest sightings are, learning each cell's
rate from visits — at a cost a sweep can afford, and with memory across missions.

What changes against `freshness`, and why:
- **learning is nearly free** (`cheap_rates.CheapRates`): a hovering UAV is told of a visit
  every round, and most bring nothing; the rate sums are folded in only when the planner
  plans;
- **presence**: the events of the last 1.2 Δt before a visit say which animals were there
  (one event per Δt each), believed for about 3 h, so a hover ends soon after a herd leaves;
- **plans are closed forms over all cells at once** instead of an enumeration of plan
  patterns: over a window of `window_min`, (A) hover here; (B) fly to j and hover there;
  (C) fly to j and come back to hover here; (D) fly to j then k among the `breadth` best
  (B) targets and hover there. Each is scored, as in `lookahead`, by the VoI it collects
  plus `residual_weight` × the VoI still buffered at the window's end (`ExpectedBuffers`).
  Only differences against (A) are computed (the cells a plan leaves alone add the same to
  every plan), from per-grid constants of each leg (`PlanTerms`, computed once): about a
  dozen numpy calls on one row of n cells for (B) and (C), plain Python over the few (D) pairs;
- **plans are reused**: a (C) or (D) plan's second leg is flown without planning again,
  and a hover is held as long as it stays the best of (A)-(C) when planned again at each
  round 1 .. `hover_hold_max` ahead (the rates as now): a plan's lead over (A) then grows in
  closed form, so that check is one small matrix product and only when (A) won; so a 700-h
  run plans a thousand or two times rather than forty thousand. The simulator flies a held
  hover in one step (`base.HoversAhead`);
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


@dataclass(frozen=True)
class RowTerms:
    """What plans from one cell over a window of `window_s` have in common whatever the rates,
    per target j, per unit IR rate (see `HarvestPlanner._row`); H(x) = C·(1 − e^(−Bx)) + f·x is
    what a head gathers in x seconds from empty."""

    window_s: float
    decay_kept: np.ndarray  # e^(−B·leg) − rw·e^(−B·window)
    first_leg: np.ndarray  # f·(leg − rw·window) + rw·H(window − leg)
    go: np.ndarray  # f·(leg − rw·window) + keep·(window − leg)
    go_mask: np.ndarray  # 0, or −inf where (B) cannot arrive in the window (and at the cell itself)
    stay_gain: float  # rw·H(window) − keep·window: the current cell's side of (B) − (A)
    back_own: np.ndarray  # H(2·leg) − 2·keep·leg: the current cell's side of (C) − (A)
    back_mask: np.ndarray

    @classmethod
    def of(cls, planner: HarvestPlanner, cell: int, window_s: float) -> RowTerms:
        return PlanTerms(planner.legs_s[cell:cell + 1], window_s, planner._b, planner._c_fresh, planner._f,
                         planner._keep, planner.settings.residual_weight, first_cell=cell).row(0)


class PlanTerms:
    """`RowTerms` of every cell of a grid (rows of `legs_s`) for one window, computed once."""

    def __init__(self, legs_s: np.ndarray, window_s: float, b: float, c_fresh: float, f: float, keep: float,
                 rw: float, first_cell: int = 0) -> None:
        def gathered(x: np.ndarray | float) -> np.ndarray:
            return c_fresh * -np.expm1(-b * np.asarray(x)) + f * np.asarray(x)

        legs = legs_s
        k_end = math.exp(-b * window_s)
        own = np.zeros(legs.shape, dtype=bool)
        own[np.arange(len(legs)), first_cell + np.arange(len(legs))] = True
        late = window_s - legs < 0
        decay_kept = np.exp(-b * legs) - rw * k_end
        first_leg = f * (legs - rw * window_s) + rw * gathered(np.maximum(window_s - legs, 0.0))
        go = f * (legs - rw * window_s) + keep * (window_s - legs)
        go_mask = np.where(late | own, -np.inf, 0.0)
        back_own = gathered(2.0 * legs) - 2.0 * keep * legs
        back_mask = np.where((window_s - 2.0 * legs < 0) | own, -np.inf, 0.0)
        stay_gain = float(rw * gathered(window_s) - keep * window_s)
        self.rows = [RowTerms(window_s, decay_kept[i], first_leg[i], go[i], go_mask[i], stay_gain,
                              back_own[i], back_mask[i]) for i in range(len(legs))]

    def row(self, cell: int) -> RowTerms:
        return self.rows[cell]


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
        self._targets_key: tuple[float, int] | None = None  # `sweep_targets`'s last answer, and when
        self._hold = 0
        ahead = np.arange(1, max(s.hover_hold_max, 0) + 1) * p.round_s  # every round: one product
        self._ahead_s = ahead.tolist()
        # a plan's lead over (A) planned τ ahead: [1, τ, 1 − e^(−Bτ)] · `_lead_terms` (see `_hold_while_best`)
        self._hold_coeff = np.column_stack([np.ones(len(ahead)), ahead, -np.expm1(-self._b * ahead)])
        self._lead_terms = np.zeros((3, n))  # max(B, C) − A; fρ(1 − rw); ρC·e^(−B·age)·decay_kept
        self.planned_hold = 0
        self.plans = 0  # how often it planned (for benchmarks)
        self.sweeping = False  # was the last decision the final sweep's?
        self._rho: np.ndarray | None = None
        self._rho_at = 0.0
        self._breadth = min(s.breadth, n - 1)
        # per cell, for `_two_legs`: (B) − (A), the first leg, ρ·C, ρ, age, ρ·C·e^(−B·age)
        self._table = np.zeros((6, n))
        self._legs_list = self.legs_s.tolist()
        self._decay_list = np.exp(-self._b * self.legs_s).tolist()
        self._near_end_terms: dict[tuple[int, float], RowTerms] = {}
        self._full = PlanTerms(self.legs_s, self._window_s, self._b, self._c_fresh, self._f, self._keep,
                               s.residual_weight)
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
        self.sweeping = False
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
                self.sweeping = True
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

    # -- for planners built on harvest's plans (`rendezvous`) --------------------------------
    def drop_plan(self) -> None:
        """Forget the rest of the plan and any held hover: the next decision plans afresh."""
        self._queue, self._hold = [], 0

    def cap_hold(self, rounds: int) -> None:
        """Hold the hover just decided for at most `rounds` more rounds."""
        self._hold = min(self._hold, max(0, rounds))

    @property
    def holding(self) -> int:
        """Rounds of the hover just decided that would be held without planning."""
        return self._hold

    def ir_rate(self, cell: int) -> float:
        """The IR per second the last plan expected at `cell` (0 before any plan)."""
        return float(self._rho[cell]) if self._rho is not None else 0.0

    def buffered(self, cell: int, now_s: float) -> float:
        """The VoI the last plan's rates expect in `cell`'s buffer at `now_s`:
        ρ·(C·(1 − e^(−B·age)) + f·age) for a head emptied `age` s ago."""
        return float(self._buffered(cell, now_s)) if self._rho is not None else 0.0

    def buffered_all(self, now_s: float) -> np.ndarray:
        """`buffered` of every cell at once."""
        return self._buffered(slice(None), now_s) if self._rho is not None else np.zeros(len(self.legs_s))

    def _buffered(self, cells: int | slice, now_s: float) -> np.ndarray:
        age = now_s - self.rates.last_visit_s[cells]
        return self._c_rho[cells] * -np.expm1(self._minus_b * age) + self._f * self._rho[cells] * age

    def take_hover(self) -> int:
        """The rounds of the hover just decided that are held without planning (`HoversAhead`):
        the simulator flies them in one step."""
        ahead, self._hold = self._hold, 0
        return ahead

    # -- planning ---------------------------------------------------------------------------
    def _refresh(self, now_s: float) -> None:
        """Bring the per-cell rate terms up to date: the IR rates are recomputed when events
        came in or every `rate_refresh_min`, the visit times at every plan."""
        rates = self.rates
        if self._rho is None or rates.has_news() or now_s - self._rho_at >= self._refresh_s:
            rho = rates.ir_rates(now_s)
            self._rho, self._rho_at = rho, now_s
            rw = self.settings.residual_weight
            self._c_rho = rho * self._c_fresh  # a head's fill from empty is ρ·(C·(1 − e^(−Bx)) + f·x)
            self._c_rho_kept = self._c_rho * (1.0 - rw)
            self._f_rho_kept = np.multiply(rho, self._f * (1.0 - rw), out=self._lead_terms[1])
            self._rho_list = rho.tolist()
            self._table[2] = self._c_rho
            self._table[3] = rho
        else:
            rates.fold()

    def _row(self, cell: int, age: np.ndarray, terms: RowTerms, out: np.ndarray | None = None
             ) -> tuple[np.ndarray, ...]:
        """Plans (B) and (C) against (A), for every target j at once: (B − A, C − A, the part
        of a first leg to j shared with (D), and ρ_j·C·e^(−B·age_j)), for cells last
        emptied `age` seconds ago and a window of `terms.window_s`.

        A plan's score is the VoI it collects plus `residual_weight` × what is still buffered
        at the window's end; the cells it does not visit add the same to every plan, so only
        differences are needed. A head emptied x seconds ago holds ρ·(C·(1 − e^(−Bx)) + f·x)
        (C = (1 − f)/B): the terms of leg j that do not depend on the plan are in `terms`.
        With `out` (`self._table`), B − A, the first leg and ρ_j·C·e^(−B·age_j) are written
        into its rows 0, 1 and 5, where `_two_legs` reads them, and ρ_j·C·e^(−B·age_j)·decay_kept
        into `_lead_terms`, where `_hold_while_best` does."""
        rho_c = self._rho_list[cell]
        go, first, decayed = (None, None, None) if out is None else (out[0], out[1], out[5])
        decayed = np.multiply(self._c_rho, np.exp(age * self._minus_b), out=decayed)  # ρ·C·e^(−B·age)
        lasting = np.multiply(decayed, terms.decay_kept, out=None if out is None else self._lead_terms[2])
        kept = self._c_rho_kept + self._f_rho_kept * age - lasting
        rho = self._rho
        first = np.add(kept, rho * terms.first_leg, out=first)
        go = np.add(kept + rho * terms.go, terms.go_mask + rho_c * terms.stay_gain, out=go)
        back = first + (rho_c * terms.back_own + terms.back_mask)
        return go, back, first, decayed

    def plan(self, cell: int, now_s: float) -> list[int]:
        """The legs of the best plan (one leg: the current cell for a hover); a hover's hold
        is left in `self.planned_hold`."""
        self._refresh(now_s)
        c = cell
        table = self._table
        age = np.subtract(now_s, self.rates.last_visit_s, out=table[4])
        window = self._window_left(now_s)
        terms = self._terms(c, window)
        go, back, _, _ = self._row(c, age, terms, table)
        best, legs = 0.0, [c]  # (A); on ties the earlier plan: (A), (B), (C), (D)
        j = int(go.argmax())
        if go[j] > best:
            best, legs = float(go[j]), [j]
        j = int(back.argmax())
        if back[j] > best:
            best, legs = float(back[j]), [j, c]
        if self._breadth >= 2:
            two = self._two_legs(c, window, go, terms)
            if two is not None and two[0] > best:
                best, legs = two
        self.planned_hold = 0
        if legs[0] == c and len(self._ahead_s):
            self.planned_hold = self._hold_while_best(c, now_s, age, go, back)
        return legs

    def _terms(self, cell: int, window: float) -> RowTerms:
        """The row of `PlanTerms` for plans from `cell` over `window` s (a shorter window only
        near the mission end, where the same few come back plan after plan: kept)."""
        if window == self._window_s:
            return self._full.row(cell)
        key = (cell, window)
        terms = self._near_end_terms.get(key)
        if terms is None:
            terms = self._near_end_terms[key] = RowTerms.of(self, cell, window)
        return terms

    def _window_left(self, at_s: float) -> float:
        """The plan window from `at_s`: `window_min`, cut at the mission end (one round at least)."""
        end = self.mission_end_s
        if end is None or at_s + self._window_s <= end:
            return self._window_s
        return max(end - at_s, self.params.round_s)

    def _two_legs(self, c: int, window: float, go: np.ndarray, terms: RowTerms
                  ) -> tuple[float, list[int]] | None:
        """(D): j then k, both among the `breadth` best (B) targets, hovering at k: (D − A, legs)."""
        # the best `breadth` by (B), with their columns of the table: go, first, c_rho, rho, age,
        # decayed. Ties (cells alike and as far away) fall as the partition leaves them; a
        # stable order instead (lowest or highest cell first) flies 3-5 % less VoI on the
        # tuning set, so this is kept (`tools/tune_freshness.py --planner harvest`).
        k = self._breadth
        pick = np.argpartition(-go, k - 1)[:k] if len(go) > k else np.argsort(-go)
        # what hovering at j from s seconds after now gathers, less what j would have kept
        # buffered, is α_j + β_j·s − γ_j·e^(−B·s) (γ: ρ_j·C·e^(−B·age_j))
        rw, f, keep = self.settings.residual_weight, self._f, self._keep
        kept, end_share = 1.0 - rw, rw * math.exp(self._minus_b * window)
        hover_end, gain = (keep - rw * f) * window, f - keep
        stay = self._rho_list[c] * terms.stay_gain
        targets, firsts = [], []
        for j, (go_j, first_j, c_rho, rho, age_j, gamma) in zip(
                pick.tolist(), self._table.take(pick, axis=1).T.tolist(), strict=True):
            if go_j != -math.inf:
                targets.append((j, (c_rho + rho * (f * age_j)) * kept + gamma * end_share + rho * hover_end,
                                rho * gain, gamma))
                firsts.append((j, first_j + stay))
        if len(targets) < 2:
            return None
        legs, decay = self._legs_list, self._decay_list
        legs_c, decay_c = legs[c], decay[c]
        best, pair = -math.inf, None
        for i, fi in firsts:
            li, di = legs_c[i], decay_c[i]
            legs_i, decay_i = legs[i], decay[i]
            for j, alpha, beta, gamma in targets:
                if j == i:
                    continue
                s = li + legs_i[j]
                if s > window:
                    continue
                v = fi + alpha + beta * s - gamma * (di * decay_i[j])
                if v > best:
                    best, pair = v, [i, j]
        return None if pair is None else (best, pair)

    def _hold_while_best(self, c: int, now_s: float, age: np.ndarray, go: np.ndarray, back: np.ndarray
                         ) -> int:
        """How many rounds a hover stays the best of (A)-(C) when planned again 1 .. `hover_hold_max`
        rounds ahead, with the rates as now and this cell emptied every round."""
        ahead = self._ahead_s
        if self._window_left(now_s + ahead[-1]) == self._window_s:
            # the same window on every row: a plan's lead over (A) grows by
            # τ·fρ(1 − rw) − (e^(−Bτ) − 1)·ρ·C·e^(−B·age)·(e^(−B·leg) − rw·e^(−B·window)):
            # one small product of the hold rows' coefficients with `_lead_terms` (fmax: a BLAS
            # may turn a masked plan's −inf into NaN, and such a plan beats nothing either way)
            terms3 = self._lead_terms
            np.maximum(go, back, out=terms3[0])
            beaten = (np.fmax.reduce(self._hold_coeff @ terms3, axis=1) > 0.0).tolist()
            return beaten.index(True) if True in beaten else len(beaten)  # rows are rounds 1, 2, ...
        for held, tau in enumerate(ahead):  # near the end the window shrinks: row by row
            go_t, back_t, _, _ = self._row(c, age + tau, self._terms(c, self._window_left(now_s + tau)))
            if float(go_t.max()) > 0.0 or float(back_t.max()) > 0.0:
                return held
        return len(ahead)

    # -- the final sweep ----------------------------------------------------------------------
    def sweep_targets(self, now_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cells worth sweeping, every cell's event rate per second, the events each would
        hold by the end), counted with the prior fitted to the cells seen."""
        rates = self.rates
        rates.fold()
        key = (now_s, rates.folds)  # asked twice at one decision: by `_sweep_is_near` and the sweep
        if self._targets_key == key:
            return self._targets
        end = now_s if self.mission_end_s is None else max(self.mission_end_s, now_s)
        prior = rates.pooled_prior()
        waiting = rates.expected_waiting(end, prior)
        events_per_s, _ = rates.rates(now_s, prior)
        self._targets_key = key
        self._targets = np.flatnonzero(waiting >= self.settings.sweep_min_events), events_per_s, waiting
        return self._targets

    def _sweep_is_near(self, now_s: float) -> bool:
        """Is the end within a generous estimate of the sweep's length (as `freshness`)?"""
        assert self._sweep is not None
        left = self._sweep.end_s - now_s
        to_sweep = len(self.sweep_targets(now_s)[0])
        near = (1.5 * to_sweep * self._side_leg_s + 2 * float(self.legs_s.max())
                + self.settings.sweep_replan_min * 60.0)
        return left <= near
