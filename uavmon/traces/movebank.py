"""Read animal tracks from a Movebank CSV export (plain, gzip or a one-CSV zip).

Movebank names the columns ``timestamp``, ``location-long``, ``location-lat`` and
``individual-local-identifier``; R's ``move`` package writes them with ``.`` and the
Movebank API with ``_``, so all three spellings (any case) are accepted, among any other
columns in any order. The delimiter (``,``, ``;`` or tab) is taken from the header.

Rows left out, each counted by reason in `RawTracks.skipped`: empty (or ``NA``/``NaN``)
coordinates, no individual, marked as outliers by Movebank (``visible`` false or
``manually-marked-outlier`` true), and repeated timestamps of one animal (the first row
in the file is kept). Anything else that is wrong stops the read with one `BadInput` line
naming the file, the line, the column and the value.
"""

from __future__ import annotations

import csv
import gzip
import io
import zipfile
import zlib
from pathlib import Path

import numpy as np

from uavmon.errors import BadInput, where
from uavmon.traces.raw import RawTracks
from uavmon.traces.timestamps import TimestampError, parse_timestamps

TIMESTAMP = "timestamp"
LONGITUDE = "location-long"
LATITUDE = "location-lat"
INDIVIDUAL = "individual-local-identifier"
REQUIRED = (TIMESTAMP, LONGITUDE, LATITUDE, INDIVIDUAL)
VISIBLE = "visible"
MANUAL_OUTLIER = "manually-marked-outlier"

SKIP_EMPTY_COORDINATES = "empty coordinates"
SKIP_NO_INDIVIDUAL = "no individual"
SKIP_OUTLIER = "marked outlier"
SKIP_DUPLICATE_FIX = "duplicate fix"
SKIP_DUPLICATE_TIMESTAMP = "duplicate timestamp, other position"

_MISSING = {"", "na", "nan", "null", "none"}
_DELIMITERS = (",", ";", "\t")


def read_movebank(path: str | Path) -> RawTracks:
    """All fixes of a Movebank CSV, sorted by animal then time (see the module docstring)."""
    path = Path(path)
    text = _decode(path, _uncompressed_bytes(path))
    header, rows, lines = _split_rows(path, text)
    columns = _locate_columns(path, header)
    skipped: dict[str, int] = {}
    keep = _usable_rows(rows, columns, skipped)
    if not keep.any():
        detail = ", ".join(f"{n} {reason}" for reason, n in skipped.items())
        raise BadInput(f"{path}: no usable fixes ({detail})")
    kept = [rows[i] for i in np.flatnonzero(keep)]
    problems: list[_RowProblem] = []
    time_s = _checked(problems, _timestamps, kept, columns[TIMESTAMP])
    lon = _checked(problems, _coordinates, kept, columns[LONGITUDE], "longitude", 180.0)
    lat = _checked(problems, _coordinates, kept, columns[LATITUDE], "latitude", 90.0)
    if problems:  # report the one that comes first in the file
        first = min(problems, key=lambda p: p.index)
        column = header[first.column].strip()
        raise BadInput(f"{where(path, int(lines[keep][first.index]), column)}: {first.detail}")
    names: dict[str, int] = {}
    i_id = columns[INDIVIDUAL]
    animal = np.fromiter((names.setdefault(row[i_id].strip(), len(names)) for row in kept),
                         dtype=np.int32, count=len(kept))
    return _without_duplicates(animal, time_s, lat, lon, list(names), str(path), skipped)


def _uncompressed_bytes(path: Path) -> bytes:
    """The file's bytes, gunzipped or unzipped when its magic bytes say so (any name)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except IsADirectoryError:
        raise BadInput(f"{path}: is a directory, not a CSV file") from None
    except OSError as exc:
        raise BadInput(f"{path}: cannot read ({exc.strerror or exc})") from None
    if data[:2] == b"\x1f\x8b":
        try:
            return gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as exc:
            raise BadInput(f"{path}: damaged gzip data ({exc})") from None
    if data[:4] == b"PK\x03\x04":
        return _single_csv_from_zip(path, data)
    return data


def _single_csv_from_zip(path: Path, data: bytes) -> bytes:
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members = [m for m in archive.namelist() if m.lower().endswith((".csv", ".csv.gz"))]
            if len(members) != 1:
                raise BadInput(f"{path}: a zip archive must hold exactly one .csv file, "
                               f"found {len(members)}")
            inner = archive.read(members[0])
    except (zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
        raise BadInput(f"{path}: damaged zip archive ({exc})") from None
    return gzip.decompress(inner) if inner[:2] == b"\x1f\x8b" else inner


def _decode(path: Path, data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise BadInput(f"{where(path, line)}: not UTF-8 text (byte 0x{data[exc.start]:02x})") from None


def _split_rows(path: Path, text: str) -> tuple[list[str], list[list[str]], np.ndarray]:
    """Header, data rows (blank lines dropped) and each row's first line number in the file."""
    if not text.strip():
        raise BadInput(f"{path}: the file is empty (expected a Movebank CSV with a header line)")
    first_line = text.split("\n", 1)[0]
    delimiter = max(_DELIMITERS, key=first_line.count)
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    rows: list[list[str]] = []
    lines: list[int] = []
    header: list[str] | None = None
    previous_end = 0
    try:
        for row in reader:
            start, previous_end = previous_end + 1, reader.line_num
            if not row or (len(row) == 1 and not row[0].strip()):
                continue
            if header is None:
                header = row
                continue
            rows.append(row)
            lines.append(start)
    except csv.Error as exc:
        raise BadInput(f"{where(path, reader.line_num)}: malformed CSV ({exc})") from None
    assert header is not None
    if not rows:
        raise BadInput(f"{path}: has a header line but no data rows")
    widths = np.fromiter(map(len, rows), dtype=np.int64, count=len(rows))
    wrong = np.flatnonzero(widths != len(header))
    if len(wrong):
        i = int(wrong[0])
        raise BadInput(f"{where(path, lines[i])}: row has {widths[i]} fields, "
                       f"the header has {len(header)}")
    return header, rows, np.array(lines, dtype=np.int64)


def _normal_name(name: str) -> str:
    return name.strip().lower().replace("_", "-").replace(".", "-")


def _locate_columns(path: Path, header: list[str]) -> dict[str, int]:
    """Index of each column we use (required ones, and optional outlier flags if present)."""
    index: dict[str, int] = {}
    for i, name in enumerate(header):
        index.setdefault(_normal_name(name), i)
    missing = [name for name in REQUIRED if name not in index]
    if missing:
        found = ", ".join(name.strip() for name in header)
        raise BadInput(f"{where(path, 1)}: missing column{'s' if len(missing) > 1 else ''} "
                       f"{', '.join(missing)} (found: {found})")
    return {name: index[name] for name in (*REQUIRED, VISIBLE, MANUAL_OUTLIER) if name in index}


def _usable_rows(rows: list[list[str]], columns: dict[str, int], skipped: dict[str, int]) -> np.ndarray:
    """Mask of rows to read; counts the others by reason into `skipped`."""
    def column_mask(i: int, test) -> np.ndarray:
        return np.fromiter((test(row[i]) for row in rows), dtype=bool, count=len(rows))

    def is_missing(value: str) -> bool:
        return value.strip().lower() in _MISSING

    keep = np.ones(len(rows), dtype=bool)
    reasons = [(SKIP_EMPTY_COORDINATES, column_mask(columns[LONGITUDE], is_missing)
                | column_mask(columns[LATITUDE], is_missing)),
               (SKIP_NO_INDIVIDUAL, column_mask(columns[INDIVIDUAL], lambda v: not v.strip()))]
    if VISIBLE in columns:
        reasons.append((SKIP_OUTLIER, column_mask(columns[VISIBLE], lambda v: v.strip().lower() == "false")))
    if MANUAL_OUTLIER in columns:
        reasons.append((SKIP_OUTLIER, column_mask(columns[MANUAL_OUTLIER],
                                                  lambda v: v.strip().lower() == "true")))
    for reason, drop in reasons:
        count = int((drop & keep).sum())
        if count:
            skipped[reason] = skipped.get(reason, 0) + count
        keep &= ~drop
    return keep


class _RowProblem(Exception):
    """A bad value in row `index` (of the rows read) of a column."""

    def __init__(self, index: int, column: int, detail: str) -> None:
        super().__init__(detail)
        self.index, self.column, self.detail = index, column, detail


def _checked(problems: list[_RowProblem], parse, *args) -> np.ndarray:
    """`parse(*args)`, or an empty array with its problem noted (so all columns get checked)."""
    try:
        return parse(*args)
    except _RowProblem as problem:
        problems.append(problem)
        return np.zeros(0)


def _timestamps(rows: list[list[str]], column: int) -> np.ndarray:
    try:
        return parse_timestamps([row[column] for row in rows])
    except TimestampError as exc:
        raise _RowProblem(exc.index, column, f"unparsable timestamp {exc.value!r} ({exc.reason})") from None


def _coordinates(rows: list[list[str]], column: int, kind: str, limit: float) -> np.ndarray:
    """Degrees of one coordinate column, each within [-limit, limit]."""
    texts = [row[column] for row in rows]
    try:
        values = np.array(texts, dtype=np.float64)
    except ValueError:
        values = None
    if values is None or np.isnan(values).any():
        for i, text in enumerate(texts):
            try:
                if not np.isnan(float(text)):
                    continue
            except ValueError:
                pass
            raise _RowProblem(i, column, f"not a number: {text!r}")
    outside = np.flatnonzero(np.abs(values) > limit)
    if len(outside):
        i = int(outside[0])
        raise _RowProblem(i, column, f"{kind} {texts[i].strip()} is outside [-{limit:g}, {limit:g}]")
    return values


def _without_duplicates(animal: np.ndarray, time_s: np.ndarray, lat: np.ndarray, lon: np.ndarray,
                        names: list[str], source: str, skipped: dict[str, int]) -> RawTracks:
    """Sort by animal then time (stable: file order among equal times) and drop repeats."""
    order = np.lexsort((time_s, animal))
    animal, time_s, lat, lon = animal[order], time_s[order], lat[order], lon[order]
    repeat = np.zeros(len(animal), dtype=bool)
    repeat[1:] = (animal[1:] == animal[:-1]) & (time_s[1:] == time_s[:-1])
    if repeat.any():
        first = np.maximum.accumulate(np.where(repeat, 0, np.arange(len(animal))))
        same_place = (lat == lat[first]) & (lon == lon[first])
        for reason, mask in ((SKIP_DUPLICATE_FIX, repeat & same_place),
                             (SKIP_DUPLICATE_TIMESTAMP, repeat & ~same_place)):
            if mask.any():
                skipped[reason] = int(mask.sum())
        keep = ~repeat
        animal, time_s, lat, lon = animal[keep], time_s[keep], lat[keep], lon[keep]
    return RawTracks(animal, time_s, lat, lon, names, source, skipped)
