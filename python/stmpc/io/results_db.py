"""Results database of a sweep: one SQLite file, one row per finished run (stdlib ``sqlite3``).

**Layout.** One table, ``runs``: the columns :data:`COLUMNS` (``TEXT``, ``INTEGER`` for
integers and booleans, ``REAL``) followed by ``run``, the JSON text of the run's full dictionary
(:meth:`stmpc.control.results.RunResult.to_dict`: states, inputs, trigger times, events, …),
with ``PRIMARY KEY`` :data:`KEY_COLUMNS`. Column values read back exactly, with two exceptions
SQLite imposes: ``-0.0`` reads back as ``0.0`` (equal, sign lost) and NaN is stored as ``NULL``
and read back as NaN; the ``run`` document keeps both as written.

**Paths.** A results path ending in ``.sqlite``, ``.sqlite3`` or ``.db`` is the database;
``.csv`` / ``.jsonl`` (the files of earlier versions) are replaced by ``.sqlite``; any other
path is a prefix and gets ``.sqlite`` appended (``results/sweep`` → ``results/sweep.sqlite``).
Beside the database SQLite keeps ``-wal`` / ``-shm`` files while it is open (and after a
writer was killed: copy or delete the three together), and :class:`ResultsStore` a zero-byte
``.lock`` file.

**Writing.** One transaction per run (``BEGIN IMMEDIATE``; ``INSERT``; ``COMMIT``): a run
counts as done once its transaction commits, and a run whose writer died before that is simply
absent (SQLite rolls it back) and is run again on resume. Duplicates are refused, not replaced
(:class:`~stmpc.errors.StmpcError`): a finished run is never overwritten, and a sweep never
writes a key twice since it holds the writer lock from reading the finished keys to its last
write.

**Crash safety: WAL with** ``synchronous=FULL`` (:attr:`ResultsStore.synchronous`). In WAL
mode a commit is one append to the ``-wal`` file; with ``FULL`` it is ``fsync``-ed before
``COMMIT`` returns, so a run that counts as done stays done whatever happens next: SIGKILL,
the OOM killer, Ctrl-C, and also an operating-system crash or power loss (the guarantee of the
fsync-ed lines of earlier versions). ``NORMAL`` would be enough against a dying *process*
(the appended frames are in the operating system's cache once ``write`` returns) and after a
power loss would only roll back the last commits, which a resume runs again identically; but
the ``fsync`` (0.5–2.5 ms on a shared SSD) is spent in the sweep's parent process while the
workers compute, so it costs no wall time until a sweep commits more than a few hundred runs
a second (measured: 200 drone runs on 2 workers take as long as with the earlier store, which
did two ``fsync`` s a run).
Set ``ResultsStore.synchronous = "NORMAL"`` for such sweeps.

**One writer.** :meth:`ResultsStore.open` takes an exclusive SQLite lock (``BEGIN EXCLUSIVE``)
on ``<database>.lock`` and holds it until :meth:`ResultsStore.close`; the operating system
releases it when the process dies. A second writer (another sweep with the same results) waits
:attr:`ResultsStore.lock_timeout` seconds and is then refused with
:class:`~stmpc.errors.StmpcError`. Readers (:meth:`ResultsStore.records`, ``stmpc export``)
need no lock: WAL lets them read a consistent snapshot while a sweep writes. Every connection
waits up to :data:`BUSY_TIMEOUT` s for a lock SQLite holds briefly (a checkpoint).

**Schema.** ``PRAGMA application_id`` = :data:`APPLICATION_ID` marks the file as a stmpc results
database and ``PRAGMA user_version`` = :data:`SCHEMA_VERSION` is its schema. A file that is not
an SQLite database, an SQLite database of another application, another schema version or with
other columns, and a damaged database (truncated, or with a damaged structure) are refused with
:class:`~stmpc.errors.StmpcError` naming the file, and left unchanged. SQLite checks the
structure of the file, not the bytes of the values: unlike the checksummed lines of the
earlier CSV/JSONL store, a bit flipped inside a stored number goes unnoticed.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import sqlite3
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, TextIO

from stmpc.errors import StmpcError

#: Columns of a run, in order (the table's and the exported CSV's). ``config_hash`` identifies
#: everything a run depends on besides the other key columns
#: (:func:`stmpc.experiments.sweep.config_hash`).
COLUMNS = (
    "scenario", "config_hash", "mode", "robust_first_step", "K", "T_max", "seed",
    "disturbance", "samples", "mean_interval", "cost", "robustness", "satisfied", "events",
    "wall_time",
)

#: Columns that identify a run (the resume key and the primary key), in sort order.
KEY_COLUMNS = ("scenario", "config_hash", "mode", "robust_first_step", "disturbance", "K",
               "T_max", "seed")

RunKey = tuple[str, str, str, bool, str, float, int, int]

#: ``PRAGMA application_id`` of a stmpc results database (ASCII ``"STMR"``).
APPLICATION_ID = 0x53544D52
#: ``PRAGMA user_version``: the schema of the database written now.
SCHEMA_VERSION = 1
#: Seconds a connection waits for a lock SQLite holds briefly (``sqlite3.connect(timeout=)``).
BUSY_TIMEOUT = 10.0
#: Suffixes a results path may already have (module docstring, *Paths*).
SUFFIXES = (".sqlite", ".sqlite3", ".db")


@dataclass(frozen=True)
class RunRecord:
    """One run: the columns of :data:`COLUMNS`.

    ``events`` counts the controller's events by kind, written ``"infeasible:2;violation:1"``
    (kinds sorted, ``""`` when none). ``wall_time`` (s) is the only field that may differ
    between two runs of the same key.
    """

    scenario: str
    config_hash: str
    mode: str
    robust_first_step: bool
    K: float
    T_max: int
    seed: int
    disturbance: str
    samples: int
    mean_interval: float
    cost: float
    robustness: float
    satisfied: bool
    events: str
    wall_time: float

    @property
    def key(self) -> RunKey:
        """The resume key (values of :data:`KEY_COLUMNS`)."""
        return tuple(getattr(self, c) for c in KEY_COLUMNS)  # type: ignore[return-value]

    @property
    def event_counts(self) -> dict[str, int]:
        """``events`` parsed back into ``{kind: count}``."""
        return parse_events(self.events)

    def to_row(self) -> list[str]:
        """The CSV fields, in :data:`COLUMNS` order (floats by ``repr``, exact)."""
        return [_format(getattr(self, c)) for c in COLUMNS]

    @classmethod
    def from_row(cls, row: Mapping[str, str]) -> RunRecord:
        """Parse a CSV row (``{column: text}``); raises ``ValueError`` when malformed."""
        values: dict[str, Any] = {}
        for f in fields(cls):
            text = row[f.name]
            if text is None:
                raise ValueError(f"missing field {f.name}")
            values[f.name] = _parse(text, f.type)
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """The record as a plain dictionary."""
        return asdict(self)


def format_events(kinds: Iterable[str]) -> str:
    """``["infeasible", "violation", "infeasible"]`` → ``"infeasible:2;violation:1"``."""
    counts = Counter(kinds)
    return ";".join(f"{kind}:{counts[kind]}" for kind in sorted(counts))


def parse_events(text: str) -> dict[str, int]:
    """Inverse of :func:`format_events`."""
    out: dict[str, int] = {}
    for item in filter(None, text.split(";")):
        kind, _, count = item.rpartition(":")
        out[kind] = int(count)
    return out


def sort_records(records: Iterable[RunRecord]) -> list[RunRecord]:
    """Records sorted by key (the order every summary is computed in)."""
    return sorted(records, key=lambda r: r.key)


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _parse(text: str, kind: str) -> Any:
    if kind == "bool":
        if text not in ("True", "False"):
            raise ValueError(f"not a boolean: {text!r}")
        return text == "True"
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    return text


# --------------------------------------------------------------------------- SQL
_FIELD_TYPES = {f.name: f.type for f in fields(RunRecord)}
_SQL_TYPES = {"str": "TEXT", "bool": "INTEGER", "int": "INTEGER", "float": "REAL"}
_TABLE_COLUMNS = COLUMNS + ("run",)
_CREATE = (
    "CREATE TABLE runs (\n"
    + "".join(f"  {c} {_SQL_TYPES[_FIELD_TYPES[c]]}"
              + ("" if _FIELD_TYPES[c] == "float" and c not in KEY_COLUMNS else " NOT NULL")
              + ",\n" for c in COLUMNS)
    + f"  run TEXT NOT NULL,\n  PRIMARY KEY ({', '.join(KEY_COLUMNS)})\n)"
)
_INSERT = (f"INSERT INTO runs ({', '.join(_TABLE_COLUMNS)}) "
           f"VALUES ({', '.join('?' * len(_TABLE_COLUMNS))})")
_SELECT = f"SELECT {', '.join(COLUMNS)} FROM runs"
_ORDER = f" ORDER BY {', '.join(KEY_COLUMNS)}"
_BY_KEY = " WHERE " + " AND ".join(f"{c} = ?" for c in KEY_COLUMNS)


def _to_sql(record: RunRecord) -> list[Any]:
    """Column values of ``record`` (booleans as 0/1, NaN as ``NULL``)."""
    out: list[Any] = []
    for c in COLUMNS:
        value = getattr(record, c)
        if isinstance(value, bool):
            value = int(value)
        elif isinstance(value, float) and math.isnan(value):
            value = None
        out.append(value)
    return out


#: What each kind of column may hold as read from SQLite (NULL only for NaN floats).
_READ_TYPES: dict[str, tuple[type, ...]] = {
    "str": (str,), "int": (int,), "bool": (int,), "float": (float, int, type(None))}


def _record(row: tuple) -> RunRecord:
    """A :class:`RunRecord` from the :data:`COLUMNS` values of one row; ``ValueError`` when a
    value is not of its column's kind (a damaged file: SQLite does not check on reading)."""
    values: dict[str, Any] = {}
    for c, value in zip(COLUMNS, row, strict=False):
        kind = _FIELD_TYPES[c]
        if not isinstance(value, _READ_TYPES[kind]) or kind == "bool" and value not in (0, 1):
            raise ValueError(f"column {c} holds {value!r}")
        if kind == "float":
            values[c] = math.nan if value is None else float(value)
        elif kind == "bool":
            values[c] = bool(value)
        else:
            values[c] = value
    return RunRecord(**values)


def _json_default(value: Any) -> Any:
    """NumPy scalars and arrays in run dictionaries become plain JSON values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def results_path(path: str | Path) -> Path:
    """The database file of a results path (module docstring, *Paths*)."""
    path = Path(path)
    if path.suffix in SUFFIXES:
        return path
    if path.suffix in (".csv", ".jsonl"):
        return path.with_suffix(".sqlite")
    return path.with_name(path.name + ".sqlite")


def _error(path: Path, exc: sqlite3.Error) -> StmpcError:
    """The :class:`StmpcError` of an SQLite error on the database ``path``."""
    text = str(exc)
    if "not a database" in text:
        return StmpcError(f"{path} is not an SQLite database ({text}), so not a results "
                          "database of stmpc; use another results path")
    if any(word in text for word in ("malformed", "corrupt", "decode")):
        return _damaged(path, text)
    if "locked" in text or "busy" in text:
        return StmpcError(f"{path} stayed locked for {BUSY_TIMEOUT:g} s ({text}); retry")
    return StmpcError(f"{path}: SQLite error: {text}")


def _damaged(path: Path, what: str) -> StmpcError:
    return StmpcError(f"{path} is damaged ({what}); its runs may be recoverable with "
                      f"`sqlite3 {path} .recover | sqlite3 NEW.sqlite`, else use another "
                      "results path")


def _document(text: Any) -> dict:
    """The run dictionary of a ``run`` value; ``ValueError`` when it is not a JSON object."""
    document = json.loads(text) if isinstance(text, str) else None
    if not isinstance(document, dict):
        raise ValueError("a run document is not a JSON object")
    return document


class ResultsStore:
    """The results database of a sweep (module docstring).

    Reading (:meth:`records`, :meth:`runs`, :meth:`count`) needs nothing opened and never
    creates the file; writing needs :meth:`open` (the writer lock) first. The sweep's parent
    process does all writing; workers only return results.
    """

    #: Seconds :meth:`open` waits for another writer's lock before refusing.
    lock_timeout = 5.0
    #: ``PRAGMA synchronous`` of the writer (module docstring, *Crash safety*).
    synchronous = "FULL"

    def __init__(self, path: str | Path):
        self.path = results_path(path)
        self.lock_path = self.path.with_name(self.path.name + ".lock")
        self._db: sqlite3.Connection | None = None
        self._lock: sqlite3.Connection | None = None

    # ----------------------------------------------------------------- schema
    def _check_schema(self, db: sqlite3.Connection) -> bool:
        """Whether the database holds the ``runs`` table (``False``: empty, no schema yet);
        :class:`StmpcError` when it is not a results database of this version."""
        own = not db.in_transaction  # one read transaction: one snapshot of the header and
        if own:                      # the tables (a writer may commit the schema meanwhile)
            db.execute("BEGIN")
        try:
            app = db.execute("PRAGMA application_id").fetchone()[0]
            version = db.execute("PRAGMA user_version").fetchone()[0]
            tables = [r[0] for r in
                      db.execute("SELECT name FROM sqlite_master WHERE type='table'")]
            columns = tuple(r[1] for r in db.execute("PRAGMA table_info(runs)"))
        finally:
            if own:
                db.execute("COMMIT")
        if app == 0 and version == 0 and not tables:
            return False
        if app == 0 and version == 0 and tables == ["runs"] and columns == _TABLE_COLUMNS:
            # our table without the header stamp: a writer killed while creating the file
            # (seen in WAL mode); the schema is ours, :meth:`open` stamps it
            return True
        if app != APPLICATION_ID:
            raise StmpcError(f"{self.path} is an SQLite database of another application "
                             f"(application_id {app:#x}, tables {', '.join(tables) or 'none'}), "
                             "not a results database of stmpc; use another results path")
        if version != SCHEMA_VERSION:
            raise StmpcError(f"{self.path} is a results database of schema version {version}, "
                             f"this version of stmpc reads version {SCHEMA_VERSION}; use "
                             "another results path (or the stmpc that wrote it)")
        if columns != _TABLE_COLUMNS:
            raise StmpcError(f"{self.path} has a runs table with columns {list(columns)}, "
                             f"expected {list(_TABLE_COLUMNS)}; use another results path")
        return True

    @contextlib.contextmanager
    def _reading(self) -> Iterator[sqlite3.Connection | None]:
        """The writer's connection when open, else a connection of its own that only reads
        (``None``: no database yet, or one without the schema). SQLite errors and values of
        the wrong kind (``ValueError``) in the block become :class:`StmpcError`."""
        if self._db is None and not self.path.exists():
            yield None
            return
        db = self._db
        try:
            if db is None:
                # mode=rw: never creates the file; read-only when the file is write-protected.
                # (A read-only connection would leave -wal / -shm files behind; the last
                # connection to close removes them.)
                db = sqlite3.connect(self.path.resolve().as_uri() + "?mode=rw", uri=True,
                                     timeout=BUSY_TIMEOUT, isolation_level=None)
                yield db if self._check_schema(db) else None
            else:
                yield db
        except sqlite3.Error as exc:
            raise _error(self.path, exc) from None
        except ValueError as exc:
            raise _damaged(self.path, str(exc)) from None
        finally:
            if db is not None and db is not self._db:
                db.close()

    # ----------------------------------------------------------------- reading
    def records(self) -> dict[RunKey, RunRecord]:
        """Finished runs by key (``{}`` when there is no database yet)."""
        with self._reading() as db:
            if db is None:
                return {}
            records = [_record(row) for row in db.execute(_SELECT)]
        return {r.key: r for r in records}

    def runs(self, keys: Iterable[RunKey] | None = None) -> dict[RunKey, dict]:
        """Full run dictionaries by key (all, or those of ``keys`` that are stored)."""
        select = f"SELECT {', '.join(COLUMNS)}, run FROM runs"
        out: dict[RunKey, dict] = {}
        with self._reading() as db:
            if db is None:
                return out
            if keys is None:
                rows = db.execute(select).fetchall()
            else:
                rows = [row for key in keys
                        for row in db.execute(select + _BY_KEY, _key_values(key))]
            for row in rows:
                out[_record(row).key] = _document(row[-1])
        return out

    def count(self) -> int:
        """How many runs the database holds."""
        with self._reading() as db:
            return 0 if db is None else db.execute("SELECT count(*) FROM runs").fetchone()[0]

    def items(self, with_runs: bool = True) -> Iterator[tuple[RunRecord, str | None]]:
        """Every run sorted by key, as its record and the JSON text of its run dictionary
        (checked to parse; ``None`` without ``with_runs``); read in one snapshot, row by
        row."""
        columns = ", ".join(COLUMNS + (("run",) if with_runs else ()))
        with self._reading() as db:
            if db is None:
                return
            for row in db.execute(f"SELECT {columns} FROM runs" + _ORDER):
                text = row[-1] if with_runs else None
                if text is not None:
                    _document(text)
                yield _record(row), text

    # ----------------------------------------------------------------- writing
    def open(self) -> ResultsStore:
        """Take the writer lock, then open (creating it when missing) the database.

        Raises :class:`StmpcError` when another process holds the lock for longer than
        :attr:`lock_timeout` s, or when the file is not a results database of this version
        (the file is then left unchanged).
        """
        if self._db is not None:
            return self
        self._acquire()
        try:
            self._db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT, isolation_level=None)
            exists = self._check_schema(self._db)
            self._db.execute("PRAGMA journal_mode=WAL")
            if not exists:
                self._create()
            elif self._db.execute("PRAGMA application_id").fetchone()[0] == 0:
                self._db.execute(f"PRAGMA application_id={APPLICATION_ID}")
                self._db.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
            if self.synchronous.upper() not in ("FULL", "NORMAL", "EXTRA"):
                raise StmpcError(f"ResultsStore.synchronous must be FULL, NORMAL or EXTRA, "
                                 f"got {self.synchronous!r}")
            self._db.execute(f"PRAGMA synchronous={self.synchronous}")
        except sqlite3.Error as exc:
            self.close()
            raise _error(self.path, exc) from None
        except BaseException:
            self.close()
            raise
        return self

    def _acquire(self) -> None:
        """Take the writer lock (module docstring, *One writer*)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._lock = sqlite3.connect(self.lock_path, timeout=self.lock_timeout,
                                         isolation_level=None)
            self._lock.execute("BEGIN EXCLUSIVE")
        except sqlite3.Error as exc:
            self.close()
            if "locked" in str(exc):
                raise StmpcError(
                    f"{self.path} is being written by another process (another sweep with "
                    "the same results?); wait for it to end or use another results path"
                ) from None
            raise StmpcError(f"{self.lock_path} (the writer lock of {self.path}): {exc}"
                             ) from None

    def _create(self) -> None:
        assert self._db is not None
        self._db.execute("BEGIN IMMEDIATE")
        self._db.execute(_CREATE)
        self._db.execute(f"PRAGMA application_id={APPLICATION_ID}")
        self._db.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
        self._db.execute("COMMIT")

    def append(self, record: RunRecord, run: Mapping[str, Any]) -> None:
        """Write one finished run in one transaction; :class:`StmpcError` when its key is
        already stored (module docstring, *Writing*)."""
        if self._db is None:
            raise StmpcError("ResultsStore.append before open()")
        document = json.dumps(run, default=_json_default, allow_nan=True,
                              separators=(",", ":"))
        db = self._db
        try:
            if db.in_transaction:  # an earlier append stopped by Ctrl-C between statements
                db.execute("ROLLBACK")
            try:
                db.execute("BEGIN IMMEDIATE")
                db.execute(_INSERT, [*_to_sql(record), document])
                db.execute("COMMIT")
            except BaseException:  # KeyboardInterrupt included: the run is not half kept
                if db.in_transaction:
                    db.execute("ROLLBACK")
                raise
        except sqlite3.IntegrityError:
            raise StmpcError(f"{self.path} already holds the run {record.key}; a finished run "
                             "is not replaced") from None
        except sqlite3.Error as exc:
            raise _error(self.path, exc) from None

    def close(self) -> None:
        """Close the database (SQLite checkpoints the WAL into it) and release the writer
        lock (idempotent)."""
        for connection in (self._db, self._lock):
            if connection is not None:
                connection.close()
        self._db = self._lock = None

    def remove(self) -> None:
        """Delete the database and its ``-wal`` / ``-shm`` files, under the writer lock
        (:class:`StmpcError` when a sweep is writing it)."""
        if self._db is not None:
            raise StmpcError(f"ResultsStore.remove of {self.path} while it is open")
        self._acquire()
        try:
            for suffix in ("", "-wal", "-shm"):
                with contextlib.suppress(FileNotFoundError):
                    self.path.with_name(self.path.name + suffix).unlink()
        finally:
            self.close()

    def __enter__(self) -> ResultsStore:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()


def _key_values(key: RunKey) -> list[Any]:
    return [int(v) if isinstance(v, bool) else v for v in key]


# --------------------------------------------------------------------------- export
def export_csv(results: str | Path, out: str | Path) -> int:
    """Write the runs of the database ``results`` to ``out`` as CSV (header :data:`COLUMNS`,
    one row per run sorted by key, floats by ``repr``: the CSV of earlier versions); returns
    the number of runs. ``out`` is replaced atomically."""
    store = _existing(results)
    count = 0
    with _replaced(Path(out)) as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(COLUMNS)
        for record, _ in store.items(with_runs=False):
            writer.writerow(record.to_row())
            count += 1
    return count


def export_jsonl(results: str | Path, out: str | Path) -> int:
    """Write the runs of ``results`` to ``out`` as JSON lines sorted by key, each the
    record's columns and ``"run"``, the run's full dictionary; returns the number of runs.
    ``out`` is replaced atomically."""
    store = _existing(results)
    count = 0
    with _replaced(Path(out)) as handle:
        for record, text in store.items():
            head = json.dumps(record.to_dict(), allow_nan=True)
            handle.write(f'{head[:-1]}, "run": {text}}}\n')
            count += 1
    return count


def _existing(results: str | Path) -> ResultsStore:
    store = ResultsStore(results)
    if not store.path.is_file():
        raise StmpcError(f"no results database at {store.path}")
    return store


@contextlib.contextmanager
def _replaced(path: Path) -> Iterator[TextIO]:
    """A text file that replaces ``path`` atomically when the block ends without error
    (a temporary file beside it, ``fsync``, ``os.replace``); removed otherwise."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
