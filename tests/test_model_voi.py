"""VoI (eq. 1, 7) and the initial reward (eqs. 2-6)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmon.errors import BadInput
from uavmon.model.params import ModelParams
from uavmon.model.voi import credibility, duration_factor, initial_reward, voi


def test_paper_defaults_give_ir_10():
    assert ModelParams().initial_reward == 10.0


def test_voi_values():
    assert voi(10.0, 0.0, 0.02) == 10.0
    assert voi(10.0, 50.0, 0.02) == pytest.approx(10.0 * math.exp(-1.0))
    assert voi(10.0, 200.0, 0.02) == pytest.approx(10.0 * math.exp(-4.0))


@given(st.floats(0, 100), st.floats(0, 1e5), st.floats(0, 1e5), st.floats(0, 1))
def test_voi_decreases_with_delay(a, d1, d2, b):
    lo, hi = sorted((d1, d2))
    assert voi(a, hi, b) <= voi(a, lo, b) <= a


def test_negative_delay_rejected():
    with pytest.raises(ValueError):
        voi(10.0, -1.0, 0.02)


@given(st.floats(0, 1), st.floats(0, 1))
def test_credibility_in_unit_interval(lam, w):
    assert 0.0 <= credibility(lam, w) <= 1.0


def test_credibility_out_of_range():
    with pytest.raises(BadInput):
        credibility(2.0, 1.0)


def test_ir_product_and_duration_cap():
    assert initial_reward(10, 0.5, 2.0, 4.0, 1.0, 2.0) == pytest.approx(10 * 0.5 * 0.5 * 0.5)
    assert duration_factor(5.0, 2.0) == 1.0
