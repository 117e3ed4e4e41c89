"""Results files under faults: torn tails, corrupted bytes, unpaired lines, other schemas,
a second writer, interrupted standalone writes. Every skipped line must be reported by a
warning naming its file, and nothing corrupted may ever be read as a finished run."""

from __future__ import annotations

import json
import re
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from stmpc.errors import StmpcError
from stmpc.io import results_io
from stmpc.io.results_io import (
    COLUMNS,
    KEY_COLUMNS,
    ResultsStore,
    RunRecord,
    write_records_csv,
)


def record(seed: int, cost: float = 0.8) -> RunRecord:
    return RunRecord(scenario="drone", config_hash="abc", mode="self_triggered",
                     robust_first_step=True, K=0.15, T_max=5, seed=seed, disturbance="uniform",
                     samples=5, mean_interval=4.0, cost=cost + seed / 9, robustness=0.1 + seed / 7,
                     satisfied=True, events="", wall_time=0.01 * seed)


def run_of(seed: int) -> dict:
    return {"seed": seed, "states": [[6.0 + seed / 3, 0.25], [7.0, -1 / 3]], "inputs": [0.5]}


WRITTEN = {record(s).key: record(s) for s in range(5)}


def write_store(prefix: Path, seeds=range(5)) -> ResultsStore:
    store = ResultsStore(prefix)
    with store:
        for s in seeds:
            store.append(record(s), run_of(s))
    return store


def read_quietly(store: ResultsStore) -> tuple[dict, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = store.records()
    return got, [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]


def names(path: Path) -> str:
    return re.escape(str(path))


def test_a_corrupted_csv_row_is_skipped_with_a_warning_and_its_run_redone(tmp_path):
    store = write_store(tmp_path / "runs")
    lines = store.csv_path.read_text().splitlines(keepends=True)
    lines[3] = lines[3].replace(",4.0,", ",4.5,", 1)  # well formed: only the checksum sees it
    store.csv_path.write_text("".join(lines))
    with pytest.warns(RuntimeWarning, match=names(store.csv_path) + r".*1 corrupted row.*line 4"):
        got = store.records()
    assert sorted(r.seed for r in got.values()) == [0, 1, 3, 4]
    assert store.ignored_lines == 1
    with store:
        store.append(record(2), run_of(2))
    got, messages = read_quietly(store)
    assert got == WRITTEN
    assert messages == [f"{store.csv_path}: 1 corrupted row(s) skipped (line 4); their runs "
                        "count as not done"]


def test_a_corrupted_json_line_unpairs_its_row_and_both_are_reported(tmp_path):
    store = write_store(tmp_path / "runs")
    lines = store.jsonl_path.read_bytes().split(b"\n")
    lines[1] = lines[1].replace(b"7.0", b"7.5")  # valid JSON, wrong content
    json.loads(lines[1])
    store.jsonl_path.write_bytes(b"\n".join(lines))
    got, messages = read_quietly(store)
    assert 1 not in {r.seed for r in got.values()} and len(got) == 4
    assert any(str(store.jsonl_path) in m and "corrupted line" in m for m in messages)
    assert any(str(store.csv_path) in m and "no valid JSON line" in m for m in messages)
    with pytest.warns(RuntimeWarning, match=names(store.jsonl_path)):
        assert 1 not in {k[-1] for k in store.runs()}


def test_a_format_2_line_without_its_checksum_field_is_not_taken_as_legacy(tmp_path):
    store = write_store(tmp_path / "runs", [0])
    store.jsonl_path.write_bytes(store.jsonl_path.read_bytes().replace(b'"sha256"', b'"sha257"'))
    got, messages = read_quietly(store)
    assert got == {} and any("corrupted line" in m for m in messages)


def test_torn_tails_are_reported_once_and_cut_before_appending(tmp_path):
    store = write_store(tmp_path / "runs")
    data = store.jsonl_path.read_bytes()
    store.jsonl_path.write_bytes(data + data[:40])  # killed while writing a sixth line
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert store.records() == WRITTEN
        store.open().close()
    messages = [str(w.message) for w in caught]
    assert len(messages) == 1 and "half-written line (40 bytes" in messages[0]
    assert str(store.jsonl_path) in messages[0]
    assert store.jsonl_path.read_bytes() == data
    with pytest.warns(RuntimeWarning, match="cut off a half-written last line"):
        store.csv_path.write_bytes(store.csv_path.read_bytes() + b"drone,abc")
        ResultsStore(tmp_path / "runs").open().close()  # a fresh store has not reported it
    assert read_quietly(store) == (WRITTEN, [])


def test_a_csv_row_without_its_json_line_is_reported(tmp_path):
    store = write_store(tmp_path / "runs", [0])
    with open(store.csv_path, "a") as handle:
        handle.write(",".join(record(1).to_row()) + "\n")
    with pytest.warns(RuntimeWarning, match=names(store.csv_path) + ".*no valid JSON line"):
        assert [r.seed for r in store.records().values()] == [0]


@pytest.mark.parametrize("header", [
    ",".join(COLUMNS[:-1]),                 # an older version without wall_time
    ",".join(COLUMNS) + ",extra",           # a newer one
    "time,altitude,velocity",               # not a results file at all
])
def test_csv_of_another_schema_is_refused_naming_the_file(tmp_path, header):
    store = ResultsStore(tmp_path / "runs")
    store.csv_path.write_text(header + "\n" + ",".join(["1"] * header.count(",")) + "1\n")
    before = store.csv_path.read_bytes()
    with pytest.raises(StmpcError, match=names(store.csv_path) + ".*another results path"):
        store.records()
    with pytest.raises(StmpcError, match=names(store.csv_path)):
        store.open()
    assert store.csv_path.read_bytes() == before and store._jsonl_fd is None


@pytest.mark.parametrize(("line", "what"), [
    ({"time": 0, "z": 6.0}, "no field"),
    ({**dict.fromkeys(KEY_COLUMNS, 1), "run": {}, "format": 3}, "format 3"),
    ({**dict.fromkeys(KEY_COLUMNS, 1), "run": [1, 2]}, "'run' not an object"),
    ({**dict.fromkeys(KEY_COLUMNS, 1), "K": "high", "run": {}}, "key fields"),
])
def test_json_lines_of_another_schema_are_refused_naming_the_file(tmp_path, line, what):
    store = ResultsStore(tmp_path / "runs")
    store.jsonl_path.write_text(json.dumps(line) + "\n")
    before = store.jsonl_path.read_bytes()
    with pytest.raises(StmpcError, match=names(store.jsonl_path) + ".*" + re.escape(what)):
        store.records()
    with pytest.raises(StmpcError, match=names(store.jsonl_path)):
        store.open()
    assert store.jsonl_path.read_bytes() == before and not store.csv_path.exists()


def test_format_1_lines_without_checksums_still_read(tmp_path):
    store = ResultsStore(tmp_path / "runs")
    legacy = {c: getattr(record(3), c) for c in KEY_COLUMNS} | {"run": run_of(3)}
    store.jsonl_path.write_text(json.dumps(legacy) + "\n")
    store.csv_path.write_text(",".join(COLUMNS) + "\n" + ",".join(record(3).to_row()) + "\n")
    assert read_quietly(store) == ({record(3).key: record(3)}, [])
    with store:
        store.append(record(4), run_of(4))
    got, messages = read_quietly(store)
    assert sorted(r.seed for r in got.values()) == [3, 4] and messages == []


def test_a_second_writer_is_refused_until_the_first_closes(tmp_path, monkeypatch):
    monkeypatch.setattr(ResultsStore, "lock_timeout", 0.1)
    first = ResultsStore(tmp_path / "runs").open()
    try:
        second = ResultsStore(tmp_path / "runs")
        with pytest.raises(StmpcError, match=names(second.jsonl_path) + ".*another process"):
            second.open()
        first.append(record(0), run_of(0))
    finally:
        first.close()
    with ResultsStore(tmp_path / "runs") as second:
        second.append(record(1), run_of(1))
    assert sorted(r.seed for r in read_quietly(second)[0].values()) == [0, 1]


def test_every_truncation_point_reads_as_the_complete_runs_before_it(tmp_path):
    """A process killed at any byte: what reads back is exactly the runs whose two lines are
    both complete (never a partial one), and appending afterwards completes the store."""
    source = write_store(tmp_path / "src")
    csv_data, jsonl_data = source.csv_path.read_bytes(), source.jsonl_path.read_bytes()
    rng = np.random.default_rng(11)
    header = csv_data.index(b"\n") + 1
    for cut in rng.integers(0, len(csv_data) + len(jsonl_data), size=60):
        # the JSON line of a run is written before its CSV row: cut the interleaved stream
        prefix = tmp_path / f"cut{cut}"
        j_end = min(int(cut), len(jsonl_data))
        j_lines = jsonl_data[:j_end].count(b"\n")
        c_budget = max(0, int(cut) - len(jsonl_data))
        c_end = header + min(c_budget, len(csv_data) - header) if j_lines else 0
        c_end = min(c_end, header + sum(len(ln) + 1 for ln in csv_data[header:].split(b"\n")
                                        [:j_lines]))
        store = ResultsStore(prefix)
        store.jsonl_path.write_bytes(jsonl_data[:j_end])
        store.csv_path.write_bytes(csv_data[:c_end])
        got, _ = read_quietly(store)
        complete = min(j_lines, max(0, csv_data[:c_end].count(b"\n") - 1))
        assert got == {record(s).key: record(s) for s in range(complete)}
        with store:
            for s in range(5):
                if record(s).key not in got:
                    store.append(record(s), run_of(s))
        assert read_quietly(store) == (WRITTEN, [])


def test_no_single_bit_flip_is_read_as_a_finished_run(tmp_path):
    """Flip one bit anywhere in either file: the store either refuses the file (only for a
    flip in the CSV header) or returns written records only, warning about whatever it lost."""
    source = write_store(tmp_path / "src")
    header_length = source.csv_path.read_bytes().index(b"\n")
    rng = np.random.default_rng(5)
    for trial in range(150):
        prefix = tmp_path / f"flip{trial}"
        store = ResultsStore(prefix)
        shutil.copy(source.csv_path, store.csv_path)
        shutil.copy(source.jsonl_path, store.jsonl_path)
        target = store.csv_path if trial % 2 else store.jsonl_path
        data = bytearray(target.read_bytes())
        at = int(rng.integers(len(data)))
        data[at] ^= 1 << int(rng.integers(8))
        target.write_bytes(bytes(data))
        try:
            got, messages = read_quietly(store)
        except StmpcError:
            assert target == store.csv_path and at <= header_length
            continue
        for key, rec in got.items():
            assert WRITTEN[key] == rec
        assert len(got) == 5 or messages, (target.name, at)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            runs = store.runs(got)
        assert all(run == run_of(key[-1]) for key, run in runs.items())


def test_standalone_csv_is_written_atomically(tmp_path, monkeypatch):
    path = tmp_path / "table.csv"
    write_records_csv(path, WRITTEN.values())
    before = path.read_bytes()

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(results_io.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_records_csv(path, [record(9)])
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]
