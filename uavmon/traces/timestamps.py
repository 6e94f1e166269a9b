"""UTC timestamps of animal fixes -> Unix seconds, vectorised over a whole column.

Accepted: Movebank's ``YYYY-MM-DD HH:MM:SS[.fff]`` (UTC) and ISO 8601 with ``T``, a ``Z``
or a ``+HH:MM`` / ``+HHMM`` / ``+HH`` offset, a date alone (midnight), seconds optional.
One regular expression splits each string; the calendar arithmetic and range checks run
on numpy arrays, so a column of 100k timestamps costs a few tens of milliseconds and no
datetime objects. Leap seconds (``:60``) count as the next minute's first second.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

_PATTERN = re.compile(
    r"\s*([0-9]{4})-([0-9]{2})-([0-9]{2})"
    r"(?:[Tt ]([0-9]{2}):([0-9]{2})(?::([0-9]{2})(?:[.,]([0-9]{1,9}))?)?)?"
    r"\s*(Z|z|UTC|GMT|[+-][0-9]{2}(?::?[0-9]{2})?)?\s*"
)
EXPECTED = "expected YYYY-MM-DD HH:MM:SS[.fff] (UTC) or ISO 8601 such as 2005-06-01T08:00:00Z"
_SECONDS_PER_DAY = 86_400


class TimestampError(ValueError):
    """A timestamp that does not parse; `index` is its position in the column."""

    def __init__(self, index: int, value: str, reason: str) -> None:
        super().__init__(f"unparsable timestamp {value!r}: {reason}")
        self.index = index
        self.value = value
        self.reason = reason


def parse_timestamps(values: Sequence[str]) -> np.ndarray:
    """Unix seconds (float64, UTC) of each timestamp string; raises `TimestampError`."""
    fields = _fixed_layout_fields(values)
    if fields is None:
        fields = _regex_fields(values)
    y, mo, d, h, mi, s, frac, offset = fields
    bad = (mo < 1) | (mo > 12)
    bad |= (d < 1) | (d > _days_in_month(y, np.clip(mo, 1, 12)))
    bad |= (h > 23) | (mi > 59) | (s > 60)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise TimestampError(i, values[i], "no such date or time of day")
    seconds = days_from_civil(y, mo, d) * _SECONDS_PER_DAY + h * 3600 + mi * 60 + s - offset
    return seconds.astype(np.float64) + frac


_Fields = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                np.ndarray]


def _fixed_layout_fields(values: Sequence[str]) -> _Fields | None:
    """Fields of a column whose strings all share one layout, ``YYYY-MM-DD HH:MM:SS[.f+][Z]``.

    The common case (every Movebank export) is read straight from the bytes, about ten
    times faster than the regular expression; anything else returns None.
    """
    if len(values) == 0:
        return None
    try:
        raw = np.array(values, dtype=np.bytes_)
    except (UnicodeEncodeError, ValueError, TypeError):
        return None
    width = raw.dtype.itemsize
    chars = np.frombuffer(raw.tobytes(), dtype=np.uint8).reshape(len(raw), width)
    zulu = chars[0, -1] == ord("Z")
    end = width - 1 if zulu else width
    if end < 19 or (end > 19 and (end == 20 or chars[0, 19] != ord("."))):
        return None
    digits = [0, 1, 2, 3, 5, 6, 8, 9, 11, 12, 14, 15, 17, 18, *range(20, end)]
    expected = {4: b"-", 7: b"-", 13: b":", 16: b":", 19: b"."}
    layout_ok = np.all((chars[:, digits] >= 48) & (chars[:, digits] <= 57))
    for column, char in expected.items():
        if column < end:
            layout_ok &= bool(np.all(chars[:, column] == char[0]))
    layout_ok &= bool(np.all((chars[:, 10] == ord(" ")) | (chars[:, 10] == ord("T"))))
    if zulu:
        layout_ok &= bool(np.all(chars[:, -1] == ord("Z")))
    if not layout_ok:
        return None
    num = chars.astype(np.int64) - 48

    def number(first: int, last: int) -> np.ndarray:
        weights = 10 ** np.arange(last - first - 1, -1, -1, dtype=np.int64)
        return num[:, first:last] @ weights

    frac = number(20, end) / 10.0 ** (end - 20) if end > 20 else np.zeros(len(raw))
    return (number(0, 4), number(5, 7), number(8, 10), number(11, 13), number(14, 16),
            number(17, 19), frac, np.zeros(len(raw), dtype=np.int64))


def _regex_fields(values: Sequence[str]) -> _Fields:
    """Fields of any accepted layout, one regular-expression match per string."""
    groups = []
    match = _PATTERN.fullmatch
    for i, text in enumerate(values):
        m = match(text)
        if m is None:
            raise TimestampError(i, text, EXPECTED)
        groups.append(m.groups())
    if not groups:
        empty = np.zeros(0, dtype=np.int64)
        return (empty, empty, empty, empty, empty, empty, np.zeros(0), empty)
    year, month, day, hour, minute, second, frac, zone = zip(*groups, strict=True)
    fraction = np.zeros(len(groups))
    if any(f is not None for f in frac):
        fraction = np.array([float("0." + (f or "0")) for f in frac])
    return (_ints(year), _ints(month), _ints(day), _ints(hour), _ints(minute), _ints(second),
            fraction, _zone_offsets(zone, values))


def days_from_civil(year: np.ndarray, month: np.ndarray, day: np.ndarray) -> np.ndarray:
    """Days since 1970-01-01 of proleptic Gregorian dates (Hinnant's algorithm, vectorised)."""
    y = year - (month <= 2)
    era = y // 400
    year_of_era = y - era * 400
    day_of_year = (153 * np.where(month > 2, month - 3, month + 9) + 2) // 5 + day - 1
    day_of_era = year_of_era * 365 + year_of_era // 4 - year_of_era // 100 + day_of_year
    return era * 146_097 + day_of_era - 719_468


def _days_in_month(year: np.ndarray, month: np.ndarray) -> np.ndarray:
    leap = ((year % 4 == 0) & (year % 100 != 0)) | (year % 400 == 0)
    lengths = np.array([0, 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31])
    return lengths[month] + (leap & (month == 2))


def _ints(texts: tuple[str | None, ...]) -> np.ndarray:
    """Digit strings (None for an absent optional field, meaning 0) as int64."""
    return np.fromiter((int(t) if t is not None else 0 for t in texts), dtype=np.int64,
                       count=len(texts))


def _zone_offsets(zones: tuple[str | None, ...], values: Sequence[str]) -> np.ndarray:
    """Seconds east of UTC for each timestamp's zone designator (none = UTC)."""
    offsets = np.zeros(len(zones), dtype=np.int64)
    cache: dict[str, int] = {}
    for i, zone in enumerate(zones):
        if zone is None or zone in ("Z", "z", "UTC", "GMT"):
            continue
        if zone not in cache:
            digits = zone[1:].replace(":", "")
            hours, minutes = int(digits[:2]), int(digits[2:] or 0)
            if hours > 23 or minutes > 59:
                raise TimestampError(i, values[i], f"no such UTC offset {zone!r}")
            cache[zone] = (hours * 3600 + minutes * 60) * (1 if zone[0] == "+" else -1)
        offsets[i] = cache[zone]
    return offsets
