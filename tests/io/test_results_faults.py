"""Results database under faults: a writer killed mid-transaction or holding the lock, a
truncated or damaged file, a file that is not a database, another application's database,
another schema, a second writer, an interrupted export. Nothing damaged may ever be read as a
finished run, and a file that is refused is left unchanged."""

from __future__ import annotations

import os
import re
import signal
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from stmpc.errors import StmpcError
from stmpc.io import results_db
from stmpc.io.results_db import (
    APPLICATION_ID,
    ResultsStore,
    RunRecord,
    export_csv,
)

PYTHON_DIR = Path(results_db.__file__).resolve().parents[2]


def record(seed: int, cost: float = 0.8) -> RunRecord:
    return RunRecord(scenario="drone", config_hash="abc", mode="self_triggered",
                     robust_first_step=True, K=0.15, T_max=5, seed=seed, disturbance="uniform",
                     samples=5, mean_interval=4.0, cost=cost + seed / 9, robustness=0.1 + seed / 7,
                     satisfied=True, events="", wall_time=0.01 * seed)


def run_of(seed: int, length: int = 2) -> dict:
    return {"seed": seed, "states": [[6.0 + seed / 3 + i, 0.25] for i in range(length)],
            "inputs": [0.5]}


WRITTEN = {record(s).key: record(s) for s in range(5)}


def write_store(path: Path, seeds=range(5), length: int = 2) -> ResultsStore:
    with ResultsStore(path) as store:
        for s in seeds:
            store.append(record(s), run_of(s, length))
    return store


def names(path: Path) -> str:
    return re.escape(str(path))


def integrity(path: Path) -> list:
    db = sqlite3.connect(path)
    try:
        return db.execute("PRAGMA integrity_check").fetchall()
    finally:
        db.close()


def run_python(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(PYTHON_DIR)}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env,
                          capture_output=True, timeout=60)


KILLED_WRITER = """
    import os, signal
    from stmpc.io import results_db
    from stmpc.io.results_db import ResultsStore, RunRecord

    store = ResultsStore({path!r}).open()
    store.append(RunRecord("drone", "abc", "self_triggered", True, 0.15, 5, 0, "uniform", 5,
                           4.0, 0.8, 0.1, True, "", 0.0), {{"seed": 0}})
    db = store._db
    db.execute("PRAGMA cache_size=1")  # a small cache: the transaction spills to the WAL
    db.execute("BEGIN IMMEDIATE")
    for seed in range(1, 4):
        values = [*results_db._to_sql(RunRecord("drone", "abc", "self_triggered", True, 0.15,
                                                5, seed, "uniform", 5, 4.0, 0.8, 0.1, True, "",
                                                0.0)), "[" + "1.5," * 40000 + "1.5]"]
        db.execute(results_db._INSERT, values)
    os.kill(os.getpid(), signal.SIGKILL)
"""


def test_a_writer_killed_mid_transaction_leaves_only_its_committed_runs(tmp_path):
    path = tmp_path / "runs.sqlite"
    proc = run_python(KILLED_WRITER.format(path=str(path)))
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    wal = path.with_name("runs.sqlite-wal")
    assert wal.stat().st_size > 100_000  # uncommitted frames were written
    store = ResultsStore(path)
    assert [k[-1] for k in store.records()] == [0]
    assert store.runs() == {record(0).key: {"seed": 0}}
    with store:  # the killed writer's lock died with it
        for s in range(1, 4):
            store.append(record(s), run_of(s))
    assert sorted(k[-1] for k in store.records()) == [0, 1, 2, 3]
    assert integrity(path) == [("ok",)] and not wal.exists()


def test_a_writer_killed_while_holding_the_lock_does_not_block_the_next(tmp_path, monkeypatch):
    path = tmp_path / "runs.sqlite"
    proc = run_python(f"""
        import os, signal
        from stmpc.io.results_db import ResultsStore
        ResultsStore({str(path)!r}).open()
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    monkeypatch.setattr(ResultsStore, "lock_timeout", 0.1)
    with ResultsStore(path) as store:
        store.append(record(0), run_of(0))
    assert list(store.records()) == [record(0).key]


def test_a_second_writer_is_refused_until_the_first_closes(tmp_path, monkeypatch):
    monkeypatch.setattr(ResultsStore, "lock_timeout", 0.1)
    first = ResultsStore(tmp_path / "runs").open()
    try:
        second = ResultsStore(tmp_path / "runs")
        with pytest.raises(StmpcError, match=names(second.path) + ".*another process"):
            second.open()
        with pytest.raises(StmpcError, match="another process"):
            second.remove()
        first.append(record(0), run_of(0))
    finally:
        first.close()
    with ResultsStore(tmp_path / "runs") as second:
        second.append(record(1), run_of(1))
    assert sorted(k[-1] for k in second.records()) == [0, 1]


def test_a_second_writer_in_another_process_is_refused(tmp_path):
    holder = ResultsStore(tmp_path / "runs").open()
    try:
        proc = run_python(f"""
            from stmpc.io.results_db import ResultsStore
            ResultsStore.lock_timeout = 0.2
            ResultsStore({str(tmp_path / "runs")!r}).open()
        """)
    finally:
        holder.close()
    assert proc.returncode == 1 and b"being written by another process" in proc.stderr


def test_every_truncation_point_is_refused_never_misread(tmp_path):
    """A database cut at any byte (a copy interrupted, a full disk): reading it whole raises
    StmpcError naming the file (cut at 0: an empty file, no runs), and a run is never read
    with a wrong value."""
    source = write_store(tmp_path / "src", range(40), length=60)  # rows over several pages
    data = source.path.read_bytes()
    assert len(data) > 8 * 4096
    rng = np.random.default_rng(11)
    cuts = {0, *range(4096, len(data), 4096), *rng.integers(1, len(data), size=40).tolist()}
    for cut in sorted(cuts):
        store = ResultsStore(tmp_path / f"cut{cut}.sqlite")
        store.path.write_bytes(data[:cut])
        if cut == 0:
            assert store.records() == {} and store.runs() == {}
            continue
        refused = names(store.path) + ".*(damaged|not an SQLite)"
        with pytest.raises(StmpcError, match=refused):
            store.runs()  # reads every page
        try:
            got = store.records()  # may not reach the lost pages: then it reads true runs
        except StmpcError as exc:
            assert re.match(refused, str(exc))
        else:
            assert got == {record(s).key: record(s) for s in range(40)}, cut


@pytest.mark.parametrize("content", [
    b"scenario,config_hash,mode\ndrone,abc,self_triggered\n",  # the CSV of an earlier version
    b'{"scenario": "drone", "run": {}}\n',                   # a JSON line
    bytes(range(256)) * 20,                                   # binary
])
def test_a_file_that_is_not_a_database_is_refused_and_left_unchanged(tmp_path, content):
    path = tmp_path / "runs.sqlite"
    path.write_bytes(content)
    store = ResultsStore(path)
    with pytest.raises(StmpcError, match=names(path) + ".*not an SQLite database"):
        store.records()
    with pytest.raises(StmpcError, match=names(path) + ".*not an SQLite database"):
        store.open()
    with pytest.raises(StmpcError, match=names(path)):
        export_csv(path, tmp_path / "out.csv")
    assert path.read_bytes() == content and store._db is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.sqlite", "runs.sqlite.lock"]


def foreign_database(path: Path, *, application_id: int = 0, user_version: int = 0,
                     columns: str = "time REAL, altitude REAL") -> bytes:
    db = sqlite3.connect(path)
    db.execute(f"CREATE TABLE runs ({columns})")
    db.execute("INSERT INTO runs VALUES (" + ", ".join("1" * (columns.count(",") + 1)) + ")")
    db.execute(f"PRAGMA application_id={application_id}")
    db.execute(f"PRAGMA user_version={user_version}")
    db.commit()
    db.close()
    return path.read_bytes()


@pytest.mark.parametrize(("kind", "message"), [
    ({}, "of another application"),
    ({"application_id": APPLICATION_ID, "user_version": 2}, "schema version 2"),
    ({"application_id": APPLICATION_ID, "user_version": 1}, "with columns"),
])
def test_another_schema_is_refused_and_left_unchanged(tmp_path, kind, message):
    path = tmp_path / "runs.sqlite"
    before = foreign_database(path, **kind)
    store = ResultsStore(path)
    with pytest.raises(StmpcError, match=names(path) + ".*" + message):
        store.records()
    with pytest.raises(StmpcError, match=names(path) + ".*" + message):
        store.open()
    assert path.read_bytes() == before and store._db is None
    assert integrity(path) == [("ok",)]


def test_an_empty_database_of_another_tool_is_taken(tmp_path):
    path = tmp_path / "runs.sqlite"
    sqlite3.connect(path).close()  # `sqlite3 runs.sqlite .quit`: an empty file
    assert ResultsStore(path).records() == {}
    write_store(path, [0])
    assert list(ResultsStore(path).records()) == [record(0).key]


def test_a_damaged_page_is_refused_naming_the_file(tmp_path):
    store = write_store(tmp_path / "runs.sqlite", range(40), length=60)
    data = bytearray(store.path.read_bytes())
    data[3 * 4096:4 * 4096] = b"\xff" * 4096  # a page overwritten
    store.path.write_bytes(bytes(data))
    for read in (store.records, store.runs):
        with pytest.raises(StmpcError, match=names(store.path) + ".*damaged.*recover"):
            read()


def test_a_damaged_run_document_is_refused(tmp_path):
    store = write_store(tmp_path / "runs.sqlite", [0, 1])
    db = sqlite3.connect(store.path)
    db.execute("UPDATE runs SET run = '{\"seed\": 1, \"sta' WHERE seed = 1")
    db.commit()
    db.close()
    assert len(store.records()) == 2  # the columns are intact
    with pytest.raises(StmpcError, match=names(store.path) + ".*damaged"):
        store.runs()
    assert store.runs([record(0).key]) == {record(0).key: run_of(0)}


def test_a_value_of_the_wrong_kind_is_refused(tmp_path):
    store = write_store(tmp_path / "runs.sqlite", [0, 1])
    db = sqlite3.connect(store.path)
    db.execute("UPDATE runs SET samples = 'many' WHERE seed = 1")
    db.commit()
    db.close()
    with pytest.raises(StmpcError, match=names(store.path) + ".*damaged.*column samples"):
        store.records()


def test_an_interrupted_export_leaves_the_old_file(tmp_path, monkeypatch):
    store = write_store(tmp_path / "runs.sqlite")
    out = tmp_path / "table.csv"
    assert export_csv(store.path, out) == 5
    before = out.read_bytes()
    with store:
        store.append(record(9), run_of(9))

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(results_db.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        export_csv(store.path, out)
    monkeypatch.undo()
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.sqlite", "runs.sqlite.lock",
                                                          "table.csv"]
    assert WRITTEN.keys() <= store.records().keys()


class _InterruptedAfter:
    """A connection that raises KeyboardInterrupt (Ctrl-C) right after running ``statement``."""

    def __init__(self, db: sqlite3.Connection, statement: str):
        self.db, self.statement = db, statement

    def execute(self, sql: str, *args):
        cursor = self.db.execute(sql, *args)
        if sql == self.statement:
            raise KeyboardInterrupt
        return cursor

    def __getattr__(self, name: str):
        return getattr(self.db, name)


@pytest.mark.parametrize("statement", ["BEGIN IMMEDIATE", results_db._INSERT])
def test_ctrl_c_inside_an_append_keeps_nothing_of_the_run_and_the_store_goes_on(tmp_path,
                                                                               statement):
    with ResultsStore(tmp_path / "runs") as store:
        store.append(record(0), run_of(0))
        db = store._db
        store._db = _InterruptedAfter(db, statement)
        with pytest.raises(KeyboardInterrupt):
            store.append(record(1), run_of(1))
        store._db = db
        assert not db.in_transaction
        store.append(record(2), run_of(2))  # the sweep's grace period still writes
    assert sorted(k[-1] for k in store.records()) == [0, 2]
    assert integrity(store.path) == [("ok",)]


def test_a_table_left_without_its_header_stamp_is_taken_as_ours(tmp_path):
    """Regression: a sweep killed while creating its database left the runs table without
    application_id / user_version; the resumed sweep refused its own file."""
    import sqlite3

    from stmpc.io import results_db

    path = tmp_path / "runs.sqlite"
    with results_db.ResultsStore(path):
        pass
    db = sqlite3.connect(path, isolation_level=None)
    db.execute("PRAGMA application_id=0")
    db.execute("PRAGMA user_version=0")
    db.close()
    store = results_db.ResultsStore(path)
    assert store.records() == {}
    with store:
        pass
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA application_id").fetchone()[0] == results_db.APPLICATION_ID
    db.close()


class _WriterCommitsMidCheck:
    """A reader's connection on which another process's writer creates the schema between
    the first and the second statement of the schema check (a sweep starting while
    ``stmpc export`` or a progress poll reads)."""

    def __init__(self, db: sqlite3.Connection, path: Path):
        self._db, self._path, self._statements = db, path, 0

    @property
    def in_transaction(self) -> bool:
        return self._db.in_transaction

    def execute(self, sql: str, *args):
        self._statements += 1
        if self._statements == 3:  # after BEGIN and the first header read
            writer = ResultsStore(self._path).open()
            writer.close()
        return self._db.execute(sql, *args)


def test_the_schema_check_reads_one_snapshot_while_a_writer_creates_the_file(tmp_path):
    path = tmp_path / "runs.sqlite"
    empty = sqlite3.connect(path)
    empty.execute("PRAGMA journal_mode=WAL")  # as the writer leaves it
    empty.close()
    reader = sqlite3.connect(path, isolation_level=None)
    try:
        # the snapshot before the writer's commit: no schema yet (not "another application")
        assert ResultsStore(path)._check_schema(_WriterCommitsMidCheck(reader, path)) is False
        assert ResultsStore(path)._check_schema(reader) is True  # and after it: ours
    finally:
        reader.close()
