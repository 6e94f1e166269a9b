"""`--param NAME=VALUES`: the value syntaxes, the names, and one clear line for each bad one."""

import itertools
from decimal import Decimal

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmon.errors import BadInput
from uavmon.sweep.values import decimal_range, integer_range, parse_param


@pytest.mark.parametrize(("text", "name", "values"), [
    ("epsilon=0:1:0.2", "epsilon", ["0", "0.2", "0.4", "0.6", "0.8", "1"]),
    ("epsilon=0:1:0.3", "epsilon", ["0", "0.3", "0.6", "0.9"]),
    ("epsilon=0:1:0.333333333333", "epsilon", ["0", "0.333333333333", "0.666666666666", "1"]),
    ("gamma=0.5,0.9", "gamma", ["0.5", "0.9"]),
    ("grid=2..8", "grid", ["2", "3", "4", "5", "6", "7", "8"]),
    ("grid=2..3,4x5", "grid", ["2", "3", "4x5"]),
    ("hours=10:30:10,45", "hours", ["10", "20", "30", "45"]),
    ("dt_stay=30", "dt-stay", ["30"]),
    ("--area-km=50,100x60", "area-km", ["50", "100x60"]),
    ("align-starts=yes,false", "align-starts", ["true", "false"]),
    ("seed= 0 .. 2 ", "seed", ["0", "1", "2"]),
    ("epsilon=1:1:0.5", "epsilon", ["1"]),
])
def test_value_syntaxes(text, name, values):
    assert parse_param(text) == (name, values)


def test_decimal_range_gives_the_floats_simulate_parses():
    """0.6 swept is the float of the text "0.6", not 3 * 0.2 = 0.6000000000000001."""
    assert [float(v) for v in decimal_range("0:1:0.2", "t")] == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    assert 3 * 0.2 != 0.6


@given(st.integers(-1000, 1000), st.integers(0, 200), st.integers(1, 999), st.integers(0, 3))
def test_decimal_range_is_evenly_spaced_and_stops_at_stop(start, count, step_units, extra_units):
    step = Decimal(step_units) / 100
    first = Decimal(start) / 10
    stop = first + count * step + Decimal(extra_units) / 400 * step  # a little past the last value
    values = [Decimal(v) for v in decimal_range(f"{first}:{stop}:{step}", "t")]
    assert len(values) == count + 1
    assert values[0] == first
    assert all(b - a == step for a, b in itertools.pairwise(values))
    assert values[-1] <= stop < values[-1] + step


@given(st.integers(-50, 50), st.integers(0, 60))
def test_integer_range_is_inclusive(start, length):
    expected = [str(v) for v in range(start, start + length + 1)]
    assert integer_range(f"{start}..{start + length}", "t") == expected


@pytest.mark.parametrize(("text", "words"), [
    ("epsilon", ["NAME=VALUES"]),
    ("=0.2", ["NAME=VALUES"]),
    ("epsilon=", ["empty"]),
    ("epsilon=0.1,,0.2", ["empty"]),
    ("epsilon=0:1", ["START:STOP:STEP", "0:1"]),
    ("epsilon=0:1:0", ["step", "positive"]),
    ("epsilon=0:1:-0.1", ["step", "positive"]),
    ("epsilon=1:0:0.1", ["empty", "1:0:0.1"]),
    ("epsilon=a:1:0.1", ["'a'", "not a number"]),
    ("epsilon=nan:1:0.1", ["finite"]),
    ("epsilon=0:1e9:1e-3", ["more than"]),
    ("grid=2..x", ["whole numbers", "2..x"]),
    ("grid=1.5..3", ["whole numbers"]),
    ("grid=8..2", ["empty", "8..2"]),
    ("grid=1..20000", ["more than"]),
    ("epsilon=0.2,0.1,0.2", ["'0.2'", "twice"]),
    ("align-starts=maybe", ["true or false", "maybe"]),
    ("align-starts=0:1:1", ["true or false"]),
    ("speed=3", ["unknown parameter", "speed", "epsilon"]),
    ("dataset=zebra", ["--dataset"]),
    ("planner=mdp", ["--planner"]),
    ("runs=5", ["--runs"]),
])
def test_bad_values_are_one_line_naming_the_param(text, words):
    with pytest.raises(BadInput) as info:
        parse_param(text)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"--param {text}")
    assert all(w in message for w in words), message
