"""Results database: exact round trip, paths, duplicates, readers beside a writer, the CSV and
JSON-lines exports, event strings."""

from __future__ import annotations

import csv
import json
import math
import sqlite3

import pytest

from stmpc.errors import StmpcError
from stmpc.io.results_db import (
    COLUMNS,
    KEY_COLUMNS,
    SCHEMA_VERSION,
    ResultsStore,
    RunRecord,
    export_csv,
    export_jsonl,
    format_events,
    parse_events,
    results_path,
    sort_records,
)


def make_record(seed: int, K: float = 0.15, cost: float = 0.8, events: str = "") -> RunRecord:
    return RunRecord(scenario="drone", config_hash="abc", mode="self_triggered",
                     robust_first_step=True, K=K, T_max=5, seed=seed, disturbance="uniform",
                     samples=5, mean_interval=4.0, cost=cost, robustness=0.1 + seed / 7,
                     satisfied=True, events=events, wall_time=0.01 * seed)


def run_of(seed: int) -> dict:
    return {"seed": seed, "states": [[6.0 + seed / 3, 0.25], [7.0, -1 / 3]], "inputs": [0.5]}


def test_columns_are_the_documented_tidy_schema():
    assert COLUMNS == ("scenario", "config_hash", "mode", "robust_first_step", "K", "T_max",
                       "seed", "disturbance", "samples", "mean_interval", "cost", "robustness",
                       "satisfied", "events", "wall_time")
    assert set(KEY_COLUMNS) <= set(COLUMNS)


def test_table_has_the_columns_the_key_and_the_version(tmp_path):
    with ResultsStore(tmp_path / "runs") as store:
        assert store._db.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
    db = sqlite3.connect(tmp_path / "runs.sqlite")
    columns = [row[1] for row in db.execute("PRAGMA table_info(runs)")]
    key = [row[1] for row in sorted(db.execute("PRAGMA table_info(runs)"), key=lambda r: r[5])
           if row[5]]
    assert columns == [*COLUMNS, "run"] and key == list(KEY_COLUMNS)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    db.close()


@pytest.mark.parametrize(("given", "file"), [
    ("runs", "runs.sqlite"), ("runs.sqlite", "runs.sqlite"), ("runs.db", "runs.db"),
    ("runs.csv", "runs.sqlite"), ("runs.jsonl", "runs.sqlite"), ("r.v2", "r.v2.sqlite"),
])
def test_results_paths_get_the_sqlite_suffix(tmp_path, given, file):
    assert results_path(tmp_path / given) == tmp_path / file


@pytest.mark.parametrize("value", [0.1 + 0.2, 1 / 3, 1e-300, math.inf, -math.inf, 5e-324])
def test_float_fields_round_trip_bit_for_bit(tmp_path, value):
    record = make_record(3, cost=value)
    assert RunRecord.from_row(dict(zip(COLUMNS, record.to_row(), strict=True))) == record
    with ResultsStore(tmp_path / "runs") as store:
        store.append(record, run_of(3))
    (back,) = ResultsStore(tmp_path / "runs").records().values()
    assert back == record and back.cost.hex() == value.hex()


def test_nan_and_negative_zero_read_back_as_documented(tmp_path):
    record = make_record(1, cost=math.nan)
    record = RunRecord(**{**record.to_dict(), "robustness": -0.0})
    with ResultsStore(tmp_path / "runs") as store:
        store.append(record, {"robustness": -0.0, "cost": math.nan})
    (back,) = store.records().values()
    assert math.isnan(back.cost) and back.robustness == 0.0
    run = store.runs()[back.key]
    assert math.copysign(1.0, run["robustness"]) == -1.0 and math.isnan(run["cost"])


def test_events_format_counts_kinds_sorted_and_parses_back():
    text = format_events(["violation", "infeasible", "infeasible", "outside_belief"])
    assert text == "infeasible:2;outside_belief:1;violation:1"
    assert parse_events(text) == {"infeasible": 2, "outside_belief": 1, "violation": 1}
    assert format_events([]) == "" and parse_events("") == {}


def test_store_writes_and_reads_back_records_and_runs(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    records = [make_record(s, events="infeasible:1" if s == 2 else "") for s in (3, 1, 2)]
    with store:
        for r in records:
            store.append(r, run_of(r.seed))
    got = ResultsStore(tmp_path / "runs.sqlite").records()
    assert sort_records(got.values()) == sorted(records, key=lambda r: r.seed)
    assert store.runs() == {r.key: run_of(r.seed) for r in records}
    wanted = [records[0].key, make_record(9).key]  # one stored, one not
    assert store.runs(wanted) == {records[0].key: run_of(3)}
    assert store.count() == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.sqlite", "runs.sqlite.lock"]


def test_numpy_values_in_a_run_are_stored_as_plain_json(tmp_path):
    np = pytest.importorskip("numpy")
    with ResultsStore(tmp_path / "runs") as store:
        store.append(make_record(0), {"states": np.arange(4.0).reshape(2, 2),
                                      "samples": np.int64(3)})
    assert store.runs()[make_record(0).key] == {"states": [[0.0, 1.0], [2.0, 3.0]],
                                                "samples": 3}


def test_reading_a_missing_database_creates_nothing(tmp_path):
    store = ResultsStore(tmp_path / "none")
    assert store.records() == {} and store.runs() == {} and store.count() == 0
    assert list(tmp_path.iterdir()) == []


def test_a_duplicate_key_is_refused_and_the_stored_run_kept(tmp_path):
    with ResultsStore(tmp_path / "runs") as store:
        store.append(make_record(0, cost=1.0), {"v": 1})
        with pytest.raises(StmpcError, match="already holds the run"):
            store.append(make_record(0, cost=2.0), {"v": 2})
        store.append(make_record(1), {"v": 3})  # the store goes on after the refusal
    records = store.records()
    assert records[make_record(0).key].cost == 1.0 and len(records) == 2
    assert store.runs()[make_record(0).key] == {"v": 1}


def test_readers_see_committed_runs_while_a_writer_is_open(tmp_path):
    writer = ResultsStore(tmp_path / "runs").open()
    try:
        reader = ResultsStore(tmp_path / "runs")
        assert reader.count() == 0
        writer.append(make_record(0), run_of(0))
        assert list(reader.records()) == [make_record(0).key]
        writer.append(make_record(1), run_of(1))
        assert reader.count() == 2
    finally:
        writer.close()


def test_append_needs_open(tmp_path):
    with pytest.raises(StmpcError, match="before open"):
        ResultsStore(tmp_path / "runs").append(make_record(0), {})


def test_remove_deletes_the_database_and_its_wal(tmp_path):
    with ResultsStore(tmp_path / "runs") as store:
        store.append(make_record(0), run_of(0))
    (tmp_path / "runs.sqlite-wal").write_bytes(b"stale")
    store.remove()
    assert store.records() == {}
    assert [p.name for p in tmp_path.iterdir()] == ["runs.sqlite.lock"]


def test_export_csv_is_the_csv_of_earlier_versions(tmp_path):
    records = [make_record(s, K=K) for K in (0.3, 0.05) for s in (1, 0)]
    with ResultsStore(tmp_path / "runs") as store:
        for r in records:
            store.append(r, run_of(r.seed))
    assert export_csv(tmp_path / "runs", tmp_path / "out" / "runs.csv") == 4
    with open(tmp_path / "out" / "runs.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [RunRecord.from_row(row) for row in rows] == sort_records(records)
    assert tuple(rows[0]) == COLUMNS and rows[0]["robust_first_step"] == "True"
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["runs.csv"]


def test_export_json_lines_hold_the_columns_and_the_run(tmp_path):
    with ResultsStore(tmp_path / "runs") as store:
        for s in (2, 0, 1):
            store.append(make_record(s), run_of(s))
    assert export_jsonl(tmp_path / "runs.sqlite", tmp_path / "runs.jsonl") == 3
    lines = [json.loads(line) for line in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert [line["seed"] for line in lines] == [0, 1, 2]
    assert lines[1] == {**make_record(1).to_dict(), "run": run_of(1)}


def test_export_of_a_missing_database_is_refused(tmp_path):
    with pytest.raises(StmpcError, match="no results database"):
        export_csv(tmp_path / "none", tmp_path / "out.csv")
    assert not (tmp_path / "out.csv").exists()


def test_stmpc_export_writes_both_files_and_refuses_nothing_to_do(tmp_path, capsys):
    from stmpc.cli import main

    with ResultsStore(tmp_path / "runs") as store:
        for s in (1, 0):
            store.append(make_record(s), run_of(s))
    assert main(["export", str(tmp_path / "runs.sqlite"), "--csv", str(tmp_path / "r.csv"),
                 "--json", str(tmp_path / "r.jsonl")]) == 0
    assert capsys.readouterr().out == (f"wrote {tmp_path / 'r.csv'} (2 runs)\n"
                                       f"wrote {tmp_path / 'r.jsonl'} (2 runs)\n")
    assert (tmp_path / "r.csv").read_text().count("\n") == 3
    assert len((tmp_path / "r.jsonl").read_text().splitlines()) == 2
    assert main(["export", str(tmp_path / "runs.sqlite")]) == 2
    assert "give --csv FILE and/or --json FILE" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "none.sqlite"), "--csv", "x.csv"]) == 2
    assert "no results database" in capsys.readouterr().err
