"""Results files: exact CSV round trip, half-written lines, header check, event strings."""

from __future__ import annotations

import csv
import json
import math

import pytest

from stmpc.errors import StmpcError
from stmpc.io.results_io import (
    COLUMNS,
    KEY_COLUMNS,
    ResultsStore,
    RunRecord,
    format_events,
    parse_events,
    sort_records,
)


def make_record(seed: int, K: float = 0.15, cost: float = 0.8, events: str = "") -> RunRecord:
    return RunRecord(scenario="drone", config_hash="abc", mode="self_triggered",
                     robust_first_step=True, K=K, T_max=5, seed=seed, disturbance="uniform",
                     samples=5, mean_interval=4.0, cost=cost, robustness=0.1 + seed / 7,
                     satisfied=True, events=events, wall_time=0.01 * seed)


def test_columns_are_the_documented_tidy_schema():
    assert COLUMNS == ("scenario", "config_hash", "mode", "robust_first_step", "K", "T_max",
                       "seed", "disturbance", "samples", "mean_interval", "cost", "robustness",
                       "satisfied", "events", "wall_time")
    assert set(KEY_COLUMNS) <= set(COLUMNS)


@pytest.mark.parametrize("value", [0.1 + 0.2, 1 / 3, 1e-300, -0.0, math.inf, -math.inf, 5e-324])
def test_float_fields_round_trip_bit_for_bit(value):
    record = make_record(3, cost=value)
    back = RunRecord.from_row(dict(zip(COLUMNS, record.to_row(), strict=True)))
    assert back == record
    assert math.copysign(1.0, back.cost) == math.copysign(1.0, value)


def test_events_format_counts_kinds_sorted_and_parses_back():
    text = format_events(["violation", "infeasible", "infeasible", "outside_belief"])
    assert text == "infeasible:2;outside_belief:1;violation:1"
    assert parse_events(text) == {"infeasible": 2, "outside_belief": 1, "violation": 1}
    assert format_events([]) == "" and parse_events("") == {}


def test_store_appends_and_reads_back_sorted(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    records = [make_record(s, events="infeasible:1" if s == 2 else "") for s in (3, 1, 2)]
    with store:
        for r in records:
            store.append(r, {"seed": r.seed, "states": [[1.0, 2.0]]})
    got = ResultsStore(tmp_path / "runs.csv").records()
    assert sort_records(got.values()) == sorted(records, key=lambda r: r.seed)
    runs = store.runs()
    assert runs[records[0].key] == {"seed": 3, "states": [[1.0, 2.0]]}
    with open(store.csv_path, newline="") as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 4


def test_half_written_trailing_lines_are_ignored_then_cut_before_appending(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    with store:
        for s in range(3):
            store.append(make_record(s), {"seed": s})
    data = store.csv_path.read_bytes()
    store.csv_path.write_bytes(data[:-7])  # the last row loses its end and newline
    assert sorted(r.seed for r in store.records().values()) == [0, 1]
    jdata = store.jsonl_path.read_bytes()
    store.jsonl_path.write_bytes(jdata + b'{"scenario": "drone", "conf')  # killed mid-line
    with store:
        store.append(make_record(2), {"seed": 2})
        store.append(make_record(4), {"seed": 4})
    assert sorted(r.seed for r in store.records().values()) == [0, 1, 2, 4]
    assert store.ignored_lines == 0
    for line in store.jsonl_path.read_text().splitlines():
        json.loads(line)
    assert store.csv_path.read_text().count("\n") == 5


def test_run_counts_as_done_only_with_both_lines(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    with store:
        store.append(make_record(0), {"seed": 0})
    with open(store.csv_path, "a") as handle:  # a CSV row whose JSON line never made it
        handle.write(",".join(make_record(1).to_row()) + "\n")
    assert [r.seed for r in store.records().values()] == [0]


def test_malformed_complete_lines_are_skipped_and_counted(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    with store:
        store.append(make_record(0), {"seed": 0})
    with open(store.csv_path, "a") as handle:
        handle.write("drone,abc,self_triggered,maybe\n")
    assert [r.seed for r in store.records().values()] == [0]
    assert store.ignored_lines == 1


def test_last_line_of_a_key_wins(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    with store:
        store.append(make_record(0, cost=1.0), {"seed": 0, "v": 1})
        store.append(make_record(0, cost=2.0), {"seed": 0, "v": 2})
    (record,) = store.records().values()
    assert record.cost == 2.0 and store.runs()[record.key]["v"] == 2


def test_other_header_is_refused(tmp_path):
    (tmp_path / "runs.csv").write_text("a,b,c\n1,2,3\n")
    with pytest.raises(StmpcError, match="columns"):
        ResultsStore(tmp_path / "runs").records()
