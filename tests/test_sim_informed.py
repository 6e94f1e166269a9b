"""The informed reference: `freshness` handed the truth about every buffer now, not the future."""

import numpy as np
import pytest
from sim_kit import small_params, wandering_world

from uavmon.planners import make_planner
from uavmon.planners.rates import ExpectedBuffers
from uavmon.sim.batch import run_once
from uavmon.sim.informed import PresentView
from uavmon.sim.oracle import BufferOracle
from uavmon.sim.references import clairvoyant_once, informed_once


@pytest.fixture(scope="module")
def small():
    return wandering_world(21, n_animals=4)  # the references' world (test_sim_references)


def test_it_counts_the_events_until_now_and_expects_the_rest(small):
    """A head's worth at `at`: its true events in (since, now], decayed to `at`, plus what the
    rates expect from max(since, now) to `at`; none of the events after now."""
    b, f, now = small.params.voi_b_per_min / 60.0, 0.1, 4 * 3600.0
    rates = np.linspace(0.001, 0.009, 9)
    expected = ExpectedBuffers(rates, b, small.params.round_s, late_worth=f)
    view = PresentView(BufferOracle(small, late_worth=f).at(now), expected)
    rng = np.random.default_rng(5)
    cells = rng.integers(0, 9, size=60)
    since = rng.uniform(0.0, 2 * now, size=60)  # some emptied after now: nothing known there
    at = np.maximum(since, now) + rng.uniform(0.0, 7200.0, size=60)
    got = view.held(cells, since, at)
    ev = small.events
    for c, s0, a, g in zip(cells, since, at, got, strict=True):
        sel = (ev.cell == c) & (ev.t_s > s0) & (ev.t_s <= now)
        known = np.sum(ev.ir[sel] * ((1 - f) * np.exp(-b * (a - ev.t_s[sel])) + f))
        guessed = expected.held(np.array([c]), np.array([max(s0, now)]), np.array([a]))[0]
        assert g == pytest.approx(known + guessed, rel=1e-9, abs=1e-9)
    assert np.any(since < now) and np.any(since > now)
    # a hover is all to come: the rates', never the trace's
    hover = view.hovered(cells, np.full(60, now), at)
    assert np.allclose(hover, expected.hovered(cells, np.full(60, now), at))


def test_knowing_the_present_flies_between_the_rates_alone_and_the_whole_truth(small):
    honest = run_once(small, "freshness", 0, 0).voi_total
    informed = informed_once(small).voi_total
    clairvoyant = clairvoyant_once(small, 0, 0).voi_total
    assert honest < informed < clairvoyant


def test_it_is_no_planner():
    from uavmon.errors import BadInput

    with pytest.raises(BadInput):
        make_planner("informed", small_params())
