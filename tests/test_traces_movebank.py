"""The Movebank reader: tolerated variations, skipped rows counted, and every error's one line."""

import gzip
import zipfile

import numpy as np
import pytest

from uavmon.errors import BadInput
from uavmon.traces import read_movebank
from uavmon.traces.movebank import (
    SKIP_DUPLICATE_FIX,
    SKIP_DUPLICATE_TIMESTAMP,
    SKIP_EMPTY_COORDINATES,
    SKIP_NO_INDIVIDUAL,
    SKIP_OUTLIER,
)

HEADER = "timestamp,location-long,location-lat,individual-local-identifier\n"
GOOD = HEADER + "2005-07-14 05:35:00,31.5,-24.5,Cilla\n2005-07-14 06:35:00,31.6,-24.4,Cilla\n"


def write(tmp_path, text, name="t.csv"):
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return path


def error_of(path):
    with pytest.raises(BadInput) as info:
        read_movebank(path)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_extra_columns_any_order_and_quoting(tmp_path):
    text = ('"event-id",individual-local-identifier,"location-lat",sensor-type,timestamp,location-long\n'
            '1,"Gabs, the elder",-24.5,gps,2005-07-14 05:35:00.500,31.5\n'
            '2,"Gabs, the elder",-24.4,gps,2005-07-14 06:35:00.000,31.6\n'
            '3,Toni,"-24.3",gps,2005-07-14T05:35:00Z,"31.7"\n')
    raw = read_movebank(write(tmp_path, text))
    assert raw.names == ["Gabs, the elder", "Toni"]
    assert raw.animal.tolist() == [0, 0, 1]
    assert raw.lat_deg.tolist() == [-24.5, -24.4, -24.3]
    assert raw.lon_deg.tolist() == [31.5, 31.6, 31.7]
    assert raw.time_s.tolist() == [1121319300.5, 1121322900.0, 1121319300.0]
    assert raw.skipped == {}


def test_bom_crlf_semicolons_and_r_style_names(tmp_path):
    text = "\ufefftimestamp;location.long;location.lat;individual.local.identifier\r\n" \
           "2005-07-14 05:35:00;31.5;-24.5;A\r\n"
    raw = read_movebank(write(tmp_path, text))
    assert raw.names == ["A"] and raw.n_fixes == 1


def test_gzip_found_by_magic_bytes_whatever_the_name(tmp_path):
    raw = read_movebank(write(tmp_path, gzip.compress(GOOD.encode()), name="export.csv"))
    assert raw.n_fixes == 2
    assert read_movebank(write(tmp_path, gzip.compress(GOOD.encode()), name="e.csv.gz")).n_fixes == 2


def test_zip_with_one_csv(tmp_path):
    path = tmp_path / "download.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("study/README.txt", "not data")
        archive.writestr("study/tracks.csv", GOOD)
    assert read_movebank(path).n_fixes == 2


def test_skipped_rows_are_counted_by_reason(tmp_path):
    text = ("timestamp,location-long,location-lat,individual-local-identifier,visible\n"
            "2005-07-14 05:00:00,31.5,-24.5,A,true\n"
            "2005-07-14 06:00:00,,-24.5,A,true\n"          # empty longitude
            "2005-07-14 07:00:00,31.5,,A,true\n"           # empty latitude
            "2005-07-14 08:00:00,NA,NA,A,true\n"           # R's missing value
            "2005-07-14 09:00:00,31.5,-24.5,,true\n"       # no individual
            "2005-07-14 10:00:00,31.9,-24.1,A,false\n"     # Movebank outlier
            "2005-07-14 05:00:00,31.5,-24.5,A,true\n"      # exact duplicate fix
            "2005-07-14 05:00:00,31.6,-24.6,A,true\n"      # same time, other place
            "2005-07-14 11:00:00,31.7,-24.7,A,true\n")
    raw = read_movebank(write(tmp_path, text))
    assert raw.skipped == {SKIP_EMPTY_COORDINATES: 3, SKIP_NO_INDIVIDUAL: 1, SKIP_OUTLIER: 1,
                           SKIP_DUPLICATE_FIX: 1, SKIP_DUPLICATE_TIMESTAMP: 1}
    assert raw.n_fixes == 2
    assert raw.lon_deg.tolist() == [31.5, 31.7]  # the first row of a repeated time is kept


def test_out_of_order_rows_are_sorted_per_animal(tmp_path):
    text = (HEADER + "2005-07-14 07:00:00,3,3,B\n2005-07-14 06:00:00,2,2,A\n"
            "2005-07-14 05:00:00,1,1,B\n2005-07-14 04:00:00,0,0,A\n")
    raw = read_movebank(write(tmp_path, text))
    assert raw.names == ["B", "A"]
    assert raw.animal.tolist() == [0, 0, 1, 1]
    assert raw.lon_deg.tolist() == [1, 3, 0, 2]
    assert np.all(np.diff(raw.time_s[:2]) > 0) and np.all(np.diff(raw.time_s[2:]) > 0)


@pytest.mark.parametrize("row, message", [
    ("2005-13-14 05:35:00,31.5,-24.5,A",
     ":3: column 'timestamp': unparsable timestamp '2005-13-14 05:35:00' (no such date or time of day)"),
    ("14/07/2005 05:35,31.5,-24.5,A", ":3: column 'timestamp': unparsable timestamp '14/07/2005 05:35' "
     "(expected YYYY-MM-DD HH:MM:SS[.fff] (UTC) or ISO 8601 such as 2005-06-01T08:00:00Z)"),
    ("2005-07-14 05:35:00,31.5,-91,A", ":3: column 'location-lat': latitude -91 is outside [-90, 90]"),
    ("2005-07-14 05:35:00,180.5,-24.5,A",
     ":3: column 'location-long': longitude 180.5 is outside [-180, 180]"),
    ("2005-07-14 05:35:00,inf,-24.5,A", ":3: column 'location-long': longitude inf is outside [-180, 180]"),
    ("2005-07-14 05:35:00,31.5,south,A", ":3: column 'location-lat': not a number: 'south'"),
    ("2005-07-14 05:35:00,31.5,-24.5", ":3: row has 3 fields, the header has 4"),
])
def test_bad_value_names_file_line_column_and_value(tmp_path, row, message):
    path = write(tmp_path, HEADER + "2005-07-14 04:35:00,31.5,-24.5,A\n" + row + "\n")
    assert error_of(path) == f"{path}{message}"


def test_line_numbers_count_blank_lines_and_multiline_fields(tmp_path):
    text = (HEADER.rstrip("\n") + ",comment\n"
            "2005-07-14 04:35:00,31.5,-24.5,A,\"two\nlines\"\n"
            "\n"
            "2005-07-14 05:35:00,31.5,-24.5,A,\n"
            "2005-07-14 06:35:00,31.5,95,A,\n")
    assert ":6: column 'location-lat': latitude 95" in error_of(write(tmp_path, text))


def test_first_bad_row_in_the_file_is_reported(tmp_path):
    text = HEADER + "2005-07-14 04:35:00,31.5,-99,A\n" + "yesterday,31.5,-24.5,A\n"
    assert ":2: column 'location-lat'" in error_of(write(tmp_path, text))


def test_missing_column_says_which_and_what_was_found(tmp_path):
    text = "timestamp,long,lat,individual-local-identifier\n2005-07-14 04:35:00,31.5,-24.5,A\n"
    assert error_of(write(tmp_path, text)).endswith(
        "t.csv:1: missing columns location-long, location-lat "
        "(found: timestamp, long, lat, individual-local-identifier)")


@pytest.mark.parametrize("content, message", [
    ("", "the file is empty"),
    ("\n  \n", "the file is empty"),
    (HEADER, "has a header line but no data rows"),
    (HEADER.rstrip("\n"), "has a header line but no data rows"),
    (HEADER + "2005-07-14 04:35:00,,,A\n", "no usable fixes (1 empty coordinates)"),
    (b"timestamp,location-long\n\xff\xfe", "t.csv:2: not UTF-8 text (byte 0xff)"),
    (b"\x1f\x8b\x08\x00garbage", "damaged gzip data"),
])
def test_empty_or_unreadable_files(tmp_path, content, message):
    assert message in error_of(write(tmp_path, content))


def test_missing_file_and_directory(tmp_path):
    assert error_of(tmp_path / "none.csv").endswith("none.csv: no such file")
    assert "is a directory" in error_of(tmp_path)
