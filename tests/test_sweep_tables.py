"""The sweep's files on their own: tables read back exactly (CSV quoting, empty floats, Parquet),
and the journal drops only a torn last line."""

import csv

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmon.errors import OperationFailed
from uavmon.sim.metrics import RunMetrics
from uavmon.sweep.journal import Journal, RunRecord, decode, encode, read_journal
from uavmon.sweep.tables import TableBuffer, read_table, write_table

SCHEMA = (("name", "str"), ("n", "int"), ("x", "float"), ("flag", "bool"))
TRICKY = {"name": ['zebra:animals=2,days=1', 'say "hi"', "two\nlines", "", "plain"],
          "n": [0, -3, 10**12, 7, 1], "x": [0.1, None, 1e-300, -2.5, 3 * 0.2],
          "flag": [True, False, True, False, True]}


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_tables_read_back_exactly(tmp_path, fmt):
    path = tmp_path / f"t.{fmt}"
    write_table(path, SCHEMA, TRICKY, fmt)
    assert read_table(path, SCHEMA) == TRICKY
    if fmt == "csv":  # and any CSV reader agrees
        rows = list(csv.reader(path.open(newline="")))
        assert rows[0] == ["name", "n", "x", "flag"] and [r[0] for r in rows[1:]] == TRICKY["name"]
        assert rows[2][2] == "" and rows[5][2] == repr(3 * 0.2) and rows[1][3] == "true"


def test_a_buffer_writes_its_parts_in_the_order_asked(tmp_path):
    table = TableBuffer(SCHEMA, "csv")
    for i in (2, 0, 1):
        table.add(i, {"name": [f"k{i}"], "n": [i], "x": [i / 3], "flag": [bool(i)]})
    table.write(tmp_path / "t.csv", [0, 1, 2, 3])  # 3 is not there yet: left out
    assert read_table(tmp_path / "t.csv", SCHEMA)["name"] == ["k0", "k1", "k2"]


def _record(run: int, curve: np.ndarray, delays: np.ndarray) -> RunRecord:
    metrics = RunMetrics(voi_total=float(curve[-1]), voi_curve=curve, delays_min=delays, events_generated=9,
                         events_collected=len(delays), encounters=2, encounter_episodes=1, visits=5)
    return RunRecord("c0ffee", "mdp", run, {"dataset": "zebra", "epsilon": 0.2}, metrics)


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=50),
       st.lists(st.floats(0, 1e6), max_size=50))
def test_journal_records_round_trip_bit_for_bit(curve, delays):
    record = _record(3, np.array(curve), np.array(delays))
    back = decode(encode(record))
    assert back.key == record.key and back.parameters == record.parameters
    assert back.metrics.voi_curve.tobytes() == record.metrics.voi_curve.tobytes()
    assert back.metrics.delays_min.tobytes() == record.metrics.delays_min.tobytes()
    assert back.metrics.voi_total == record.metrics.voi_total and back.metrics.visits == 5


def test_a_torn_last_line_is_dropped_and_cut_before_appending(tmp_path):
    path = tmp_path / "journal.jsonl"
    lines = [encode(_record(k, np.arange(1.0, 4.0), np.array([1.5]))) for k in range(3)]
    path.write_text(lines[0] + lines[1] + lines[2][:40])
    records, valid = read_journal(path)
    assert [r.run for r in records] == [0, 1] and valid == len(lines[0]) + len(lines[1])
    journal = Journal(path)
    journal.append(_record(7, np.arange(1.0, 4.0), np.array([])))
    journal.close()
    assert [r.run for r in read_journal(path)[0]] == [0, 1, 7]


def test_a_damaged_line_inside_the_journal_is_an_error_naming_it(tmp_path):
    path = tmp_path / "journal.jsonl"
    good = encode(_record(0, np.arange(1.0, 4.0), np.array([1.5])))
    path.write_text(good + "{not json}\n" + good)
    with pytest.raises(OperationFailed, match=r"journal.jsonl:2: not a run record"):
        read_journal(path)
