"""The link's round-trip estimator (RFC 6298): the first timeout, the smoothing, the bounds,
the back-off and Karn's rule. Pure arithmetic: no sockets."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmon.mavlink.resend_timer import CEILING_S, FLOOR_S, Exchange, ResendTimer

rtts = st.floats(min_value=0.0, max_value=30.0, allow_nan=False)
# A history: a sample (a float) or a timeout (None), in any order.
events = st.lists(st.one_of(rtts, st.none()), max_size=60)
firsts = st.floats(min_value=0.01, max_value=60.0, allow_nan=False)


def replay(timer: ResendTimer, history: list[float | None]) -> None:
    for event in history:
        if event is None:
            timer.back_off()
        else:
            timer.sample(event)


def test_before_any_sample_the_wait_is_the_callers_fixed_timeout_which_is_also_the_ceiling():
    timer = ResendTimer()
    assert timer.rto() is None and timer.timeout(0.5) == 0.5
    timer.back_off()
    assert timer.timeout(0.5) == 0.5  # never longer than the fixed wait of old
    timer.sample(0.01)  # RTO 0.03
    for expected in (0.03, 0.06, 0.12, 0.24, 0.48, 0.5, 0.5):
        assert timer.timeout(0.5) == pytest.approx(expected)
        timer.back_off()
    assert timer.timeout(10.0) == pytest.approx(0.03 * 2 ** 7)  # a longer ceiling of its own


def test_the_first_sample_and_the_next_follow_rfc_6298():
    timer = ResendTimer(floor_s=0.001, ceiling_s=10.0)
    timer.sample(0.1)
    state = timer.state()
    assert state.srtt_s == pytest.approx(0.1) and state.rttvar_s == pytest.approx(0.05)
    assert timer.rto() == pytest.approx(0.1 + 4 * 0.05)
    timer.sample(0.3)
    rttvar = 0.75 * 0.05 + 0.25 * abs(0.1 - 0.3)
    srtt = 0.875 * 0.1 + 0.125 * 0.3
    assert timer.state().srtt_s == pytest.approx(srtt) and timer.state().rttvar_s == pytest.approx(rttvar)
    assert timer.timeout(0.5) == pytest.approx(srtt + 4 * rttvar)  # the caller's first no longer counts


def test_a_steady_fast_link_settles_at_the_floor_far_below_the_first_timeout():
    timer = ResendTimer()
    for _ in range(100):
        timer.sample(0.002)
    assert timer.timeout(0.5) == pytest.approx(max(FLOOR_S, 0.002 + 4 * timer.state().rttvar_s))
    assert timer.timeout(0.5) < 0.05


@given(events, firsts)
def test_the_timeout_stays_within_floor_and_ceiling(history, first):
    timer = ResendTimer()
    replay(timer, history)
    assert min(FLOOR_S, first) <= timer.timeout(first) <= first
    assert timer.rto() is None or FLOOR_S <= timer.rto() <= CEILING_S


@given(events, firsts)
def test_each_timeout_doubles_the_wait_until_the_ceiling(history, first):
    timer = ResendTimer()
    replay(timer, history)
    before = timer.timeout(first)
    timer.back_off()
    doubled = before if timer.rto() is None else min(2 * before, first)
    assert timer.timeout(first) == pytest.approx(doubled)


@given(events, rtts, firsts)
def test_a_fresh_sample_ends_the_back_off(history, rtt, first):
    timer = ResendTimer()
    replay(timer, history)
    for _ in range(5):
        timer.back_off()
    timer.sample(rtt)
    assert timer.state().doublings == 0
    assert timer.timeout(first) == pytest.approx(min(first, timer.rto()))


def test_karn_a_request_sent_twice_gives_no_sample_and_keeps_the_back_off():
    timer = ResendTimer()
    exchange = Exchange(timer)
    exchange.sent()
    timer.back_off()
    exchange.sent()  # the resend
    assert exchange.answered() is None
    assert timer.state().samples == 0 and timer.state().doublings == 1
    exchange.sent()  # the next request, sent once
    rtt = exchange.answered()
    assert rtt is not None and rtt >= 0.0
    assert timer.state().samples == 1 and timer.state().doublings == 0


def test_an_answer_to_nothing_sent_is_not_a_sample():
    timer = ResendTimer()
    assert Exchange(timer).answered() is None and timer.state().samples == 0


@pytest.mark.parametrize("floor, ceiling", [(0.0, 1.0), (2.0, 1.0), (-1.0, 1.0)])
def test_bounds_must_make_sense(floor, ceiling):
    with pytest.raises(ValueError):
        ResendTimer(floor, ceiling)
