"""Every number of the model in one place, with the paper's defaults (Table 1, PAPER.md).

Values the paper leaves open (γ, Δt, the cluster-head range, the altitude) are named here
with a documented default so that a run's JSON can record every parameter it used.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from uavmon.errors import BadInput


@dataclass(frozen=True)
class ModelParams:
    """Parameters of one simulated (or flown) scenario."""

    # Network (Table 1: 100 km x 100 km; grid 4x4 for the results).
    area_w_m: float = 100_000.0
    area_h_m: float = 100_000.0
    rows: int = 4
    cols: int = 4
    # Time and UAV (Table 1: 1 round = 60 s; speed 1 km/round).
    round_s: float = 60.0
    speed_mps: float = 1000.0 / 60.0
    # Value of information VoI(t) = A * exp(-B t), A_i = IR_i (eq. 1, 7); B per minute.
    voi_b_per_min: float = 0.02
    # Initial reward IR = sigma * C * I_dist * I_dura (eq. 6), C = lambda * W (eq. 2),
    # I_dist = alpha / A_est (eq. 3), I_dura = T / T_max (eq. 4). Table 1 gives IR = 10.
    sigma: float = 10.0
    credibility_lambda: float = 1.0
    credibility_w: float = 1.0
    dist_alpha: float = 1.0
    dist_area_est: float = 1.0
    dura_t: float = 1.0
    dura_t_max: float = 1.0
    # Planner reward when a visited cell had no event (eq. 11).
    r_negative: float = -1.0
    # Direct-observation radius r (Table 1: 200 m).
    observe_radius_m: float = 200.0
    # Events: a stay yields one event every dt_stay_s (Δt, not given by the paper).
    dt_stay_s: float = 3600.0
    # Q-learning (ε = 0.2 for the results; γ not given).
    epsilon: float = 0.2
    gamma: float = 0.9
    # Cluster-head communication range (not given): collection at the cell centre.
    collect_range_m: float = 50.0
    # Flight altitude above home for missions (not given), and the safety ceiling.
    alt_m: float = 100.0
    alt_limit_m: float = 120.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise BadInput(f"grid must have at least 1x1 cells, got {self.rows}x{self.cols}")
        if self.area_w_m <= 0 or self.area_h_m <= 0:
            raise BadInput(f"area must be positive, got {self.area_w_m} m x {self.area_h_m} m")
        if not 0.0 <= self.epsilon <= 1.0:
            raise BadInput(f"epsilon must be within [0, 1], got {self.epsilon}")
        if not 0.0 <= self.gamma <= 1.0:
            raise BadInput(f"gamma must be within [0, 1], got {self.gamma}")
        for name in ("round_s", "speed_mps", "dt_stay_s", "dura_t_max", "dist_area_est"):
            if getattr(self, name) <= 0:
                raise BadInput(f"{name} must be positive, got {getattr(self, name)}")
        if self.voi_b_per_min < 0:
            raise BadInput(f"voi_b_per_min must not be negative, got {self.voi_b_per_min}")

    @property
    def initial_reward(self) -> float:
        """IR of one homogeneous event (the paper's experiments use one value for all)."""
        from uavmon.model.voi import credibility, initial_reward

        return initial_reward(
            sigma=self.sigma,
            credibility=credibility(self.credibility_lambda, self.credibility_w),
            alpha=self.dist_alpha,
            area_est=self.dist_area_est,
            duration=self.dura_t,
            duration_max=self.dura_t_max,
        )

    def with_(self, **changes: Any) -> ModelParams:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Every parameter, for result JSON (`parameters`)."""
        data = asdict(self)
        extra = data.pop("extra")
        data.update(extra)
        data["initial_reward"] = self.initial_reward
        return data

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in fields(cls) if f.name != "extra"]
