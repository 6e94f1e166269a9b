"""Timestamps: both parsing paths agree with Python's datetime on every accepted layout."""

from datetime import datetime, timedelta, timezone

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavmon.traces.timestamps import TimestampError, days_from_civil, parse_timestamps

moments = st.datetimes(min_value=datetime(1900, 1, 1), max_value=datetime(2100, 12, 31),
                       timezones=st.just(timezone.utc)).map(
    lambda d: d.replace(microsecond=d.microsecond // 1000 * 1000))  # Movebank keeps milliseconds
offsets = st.integers(min_value=-14 * 60, max_value=14 * 60).map(lambda m: timedelta(minutes=m))


def _offset_text(offset: timedelta, colon: bool) -> str:
    minutes = int(offset.total_seconds() // 60)
    sign = "+" if minutes >= 0 else "-"
    h, m = divmod(abs(minutes), 60)
    return f"{sign}{h:02d}{':' if colon else ''}{m:02d}"


@settings(max_examples=150, deadline=None)
@given(st.lists(moments, min_size=1, max_size=20), st.sampled_from([" ", "T"]), st.booleans())
@pytest.mark.slow
def test_fixed_layout_column_matches_datetime(values, sep, zulu):
    """A column in one layout (the fast path) parses to exact Unix seconds (ms resolution)."""
    texts = [v.strftime(f"%Y-%m-%d{sep}%H:%M:%S.") + f"{v.microsecond // 1000:03d}" + ("Z" if zulu else "")
             for v in values]
    expected = [v.timestamp() for v in values]
    assert parse_timestamps(texts) == pytest.approx(expected, abs=1e-6)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(moments, offsets, st.sampled_from(["plain", "Z", "colon", "compact", "date"])),
                min_size=1, max_size=20))
@pytest.mark.slow
def test_mixed_layouts_and_offsets_match_datetime(items):
    texts, expected = [], []
    for moment, offset, style in items:
        if style == "date":
            texts.append(moment.strftime("%Y-%m-%d"))
            expected.append(moment.replace(hour=0, minute=0, second=0, microsecond=0).timestamp())
            continue
        local = moment + offset if style in ("colon", "compact") else moment
        text = local.strftime("%Y-%m-%dT%H:%M:%S")
        if moment.microsecond:
            text += f".{moment.microsecond // 1000:03d}"
        if style == "Z":
            text += "Z"
        elif style in ("colon", "compact"):
            text += _offset_text(offset, colon=style == "colon")
        texts.append(text)
        expected.append(moment.timestamp())
    assert parse_timestamps(texts) == pytest.approx(expected, abs=1e-6)


@given(st.dates(min_value=datetime(1, 1, 1).date(), max_value=datetime(9999, 12, 31).date()))
def test_days_from_civil_matches_the_calendar(day):
    epoch = datetime(1970, 1, 1).date()
    got = days_from_civil(np.array([day.year]), np.array([day.month]), np.array([day.day]))
    assert int(got[0]) == (day - epoch).days


def test_minutes_only_and_leap_day():
    got = parse_timestamps(["2005-07-14 05:35", "2004-02-29 00:00:00", "2016-12-31 23:59:60"])
    assert got.tolist() == [1121319300.0, 1078012800.0, 1483228800.0]


@pytest.mark.parametrize("bad, index", [
    (["2005-07-14 05:35:00", "2005-02-29 00:00:00"], 1),  # not a leap year
    (["2005-07-14 24:00:00"], 0),
    (["2005-07-14 05:60:00"], 0),
    (["2005-00-10 05:00:00"], 0),
    (["now"], 0),
    (["NaT"], 0),
    (["", "2005-07-14 05:35:00"], 0),
    (["2005-07-14 05:35:00+25:00"], 0),
    (["2005-7-14 05:35:00"], 0),
])
def test_rejected_with_the_row_index(bad, index):
    with pytest.raises(TimestampError) as info:
        parse_timestamps(bad)
    assert info.value.index == index and info.value.value == bad[index]
