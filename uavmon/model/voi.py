"""Value of information and initial reward (paper eqs. 1-7).

VoI_i(t) = A_i * exp(-B * t) with A_i = IR_i, t the delay between the event and its
collection. IR_i = sigma * C_i * I_dist * I_dura.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from uavmon.errors import BadInput


def voi(initial: ArrayLike, delay_min: ArrayLike, b_per_min: float) -> np.ndarray | float:
    """VoI of events collected `delay_min` minutes after they happened (eq. 1, 7).

    Works element-wise on arrays; a negative delay (collected before it happened) is an error
    in the caller, so it is rejected rather than rewarded above A.
    """
    delay = np.asarray(delay_min, dtype=float)
    if np.any(delay < 0):
        raise ValueError("VoI delay must not be negative")
    out = np.asarray(initial, dtype=float) * np.exp(-b_per_min * delay)
    return float(out) if out.ndim == 0 else out


def credibility(impact: float, weight: float) -> float:
    """C_i = lambda * W_i, bounded to [0, 1] as the paper requires (eq. 2)."""
    value = impact * weight
    if not 0.0 <= value <= 1.0:
        raise BadInput(f"credibility lambda*W must lie in [0, 1], got {impact}*{weight}={value}")
    return value


def distance_factor(alpha: float, area_est: float) -> float:
    """I_dist = alpha / A_est: a smaller estimated area is a more credible sighting (eq. 3)."""
    if area_est <= 0:
        raise BadInput(f"estimated area A_est must be positive, got {area_est}")
    return alpha / area_est


def duration_factor(duration: float, duration_max: float) -> float:
    """I_dura = T / T_max, capped at 1: 0 < I_dura <= 1 (eq. 4)."""
    if duration_max <= 0 or duration <= 0:
        raise BadInput(f"event duration and T_max must be positive, got {duration}, {duration_max}")
    return min(duration / duration_max, 1.0)


def initial_reward(sigma: float, credibility: float, alpha: float, area_est: float,
                   duration: float, duration_max: float) -> float:
    """IR_i = sigma * C_i * I_dist * I_dura (eq. 6); Table 1's defaults give 10."""
    return sigma * credibility * distance_factor(alpha, area_est) * duration_factor(duration, duration_max)
