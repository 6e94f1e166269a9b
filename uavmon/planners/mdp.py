"""The paper's planner: Q-learning over the grid MDP, exactly Algorithm 1 and eq. 10.

How the paper's wording maps to this code:

- States are cells; the actions of a cell are the grid's valid ones in the paper's order
  (N, E, S, W, NE, SE, SW, NW, stay; fewer at edges), from `Grid.action_table`. Q(s, a)
  starts at 0 for every valid pair.
- Line 3, "RandomNumber ← Random(0, 1)": one uniform u in [0, 1) per decision.
- Lines 4-6, "if RandomNumber ≤ ε: a random action": the test is `u < ε`, which has the
  same probability for a continuous u and makes ε = 0 never and ε = 1 always explore
  (with u in [0, 1), `u ≤ 0` would still fire when u is exactly 0).
  The random action is uniform over the cell's valid actions (stay included).
- Lines 8-9, "if all Q(s, a) have the same value: a random action": exact float equality
  of every valid action's Q; uniform over the valid actions.
- Line 11, "Action[max_a Q(s,a).index]": the index of the maximum, read literally as the
  first action holding it in the paper's order. So ties that are not "all equal" (say
  N = E = 0 > S = -1) go to the earliest action (N), with no random draw.
- Lines 15-16, eq. 10, Q(s, a) ← R(s, a) + γ·max_a' Q(s', a'): after the visit to
  s' = the chosen cell, R = Σ IR of the events it handed over, or R_negative when there
  were none (eq. 11, `reward_of`). No learning rate: the paper's update replaces Q(s, a).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from uavmon.model.grid import Grid
from uavmon.model.params import ModelParams
from uavmon.planners.base import Visit, reward_of
from uavmon.planners.draws import Draws


class MdpPlanner:
    """ε-greedy Q-learning with the paper's update; one Q table per reset."""

    name = "mdp"

    def __init__(self, params: ModelParams) -> None:
        self.params = params
        self.epsilon = params.epsilon
        self.gamma = params.gamma

    def reset(self, grid: Grid, start: int, rng: np.random.Generator) -> None:
        self.grid = grid
        self._actions = [[a for a, _ in pairs] for pairs in grid.action_table]
        self._targets = [[t for _, t in pairs] for pairs in grid.action_table]
        self._q = [[0.0] * len(pairs) for pairs in grid.action_table]
        self._draws = Draws(rng)
        # Decisions waiting for their visit, oldest first: (state, index of the action).
        # A queue, not one slot, so a flight loop may decide the next leg before it lands.
        self._pending: deque[tuple[int, int]] = deque()

    def decide(self, cell: int, now_s: float) -> int:
        q = self._q[cell]
        draws = self._draws
        if draws.uniform() < self.epsilon:
            k = draws.below(len(q))
        else:
            best = max(q)
            k = draws.below(len(q)) if best == min(q) else q.index(best)
        self._pending.append((cell, k))
        return self._targets[cell][k]

    def learn(self, visit: Visit) -> None:
        """Eq. 10 for the oldest pending decision; a handover nobody decided (the start
        cell's at t = 0) carries no transition and leaves Q as it is."""
        if not self._pending:
            return
        state, k = self._pending.popleft()
        target = self._targets[state][k]
        if visit.cell != target:
            raise ValueError(f"mdp: visit to cell {visit.cell}, but the pending decision was cell {target}")
        self._q[state][k] = reward_of(visit, self.params) + self.gamma * max(self._q[target])

    def q_value(self, cell: int, action: int) -> float:
        """Q(cell, action) for an action index of `ACTION_NAMES`; KeyError if not valid there."""
        try:
            return self._q[cell][self._actions[cell].index(action)]
        except ValueError:
            raise KeyError(f"action {action} is not valid at cell {cell}") from None

    def q_table(self) -> np.ndarray:
        """(n_cells, 9) copy of Q; NaN where an action is not valid."""
        table = np.full((len(self._q), 9), np.nan)
        for cell, (actions, values) in enumerate(zip(self._actions, self._q, strict=True)):
            table[cell, actions] = values
        return table
