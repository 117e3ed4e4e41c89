"""Results files of a sweep: one tidy CSV row per run and one JSON line per full run.

A results *store* is a pair of files sharing a prefix, ``<prefix>.csv`` and ``<prefix>.jsonl``.
The CSV has the columns :data:`COLUMNS` (one row per run, numbers written with ``repr`` so
they read back bit for bit); the JSONL holds, per run, the key columns, ``"format":``
:data:`JSONL_FORMAT`, the SHA-256 of the run's CSV row (``row_sha256``), the run's full
dictionary (:meth:`stmpc.control.results.RunResult.to_dict`: states, inputs, trigger times,
events, …) and, last, the SHA-256 of the line itself (``sha256``).

Crash safety. Each line is appended whole by one ``write`` on an ``O_APPEND`` descriptor, then
``fsync``-ed; the JSON line of a run is written before its CSV row, and a run counts as done
only when both are present and the row's checksum is the one its JSON line records. A trailing
line without its newline (a process killed while writing) is ignored on reading and cut off
before the next append. A complete line that fails to parse or to verify (a corrupted file) is
skipped, and so is a CSV row without its JSON line; every skipped line is reported by a
``RuntimeWarning`` naming the file, and its run is simply run again. Readers keep the last line
of a key, so a run written twice is counted once. Files of another schema (other CSV columns,
JSON lines of another format or without the key fields) are refused with
:class:`~stmpc.errors.StmpcError`, never misparsed. JSON lines written before the checksums
(format 1: no ``format``, ``row_sha256`` and ``sha256`` fields) are still read, unverified.

One process appends at a time: :meth:`ResultsStore.open` takes an advisory lock (``flock``) on
the JSONL, released when the store is closed or its process dies.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import time
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from stmpc.errors import StmpcError

#: Columns of the CSV file, in order. ``config_hash`` identifies everything a run depends on
#: besides the other key columns (see :func:`stmpc.experiments.sweep.config_hash`).
COLUMNS = (
    "scenario", "config_hash", "mode", "robust_first_step", "K", "T_max", "seed",
    "disturbance", "samples", "mean_interval", "cost", "robustness", "satisfied", "events",
    "wall_time",
)

#: Columns that identify a run (the resume key), in sort order.
KEY_COLUMNS = ("scenario", "config_hash", "mode", "robust_first_step", "disturbance", "K",
               "T_max", "seed")

RunKey = tuple[str, str, str, bool, str, float, int, int]


@dataclass(frozen=True)
class RunRecord:
    """One run as a CSV row (the columns of :data:`COLUMNS`).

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


def _json_default(value: Any) -> Any:
    """NumPy scalars and arrays in run dictionaries become plain JSON values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


#: Format of the JSON lines written now (1: before the ``row_sha256`` / ``sha256`` fields).
JSONL_FORMAT = 2
_SHA_MARK = b', "sha256": "'
_JSON_KEYS = KEY_COLUMNS + ("run",)
#: Stands for "any CSV row" in the row checksums of a key with an unverified format-1 line.
_ANY_ROW = "*"


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _complete_lines(path: Path) -> tuple[list[bytes], int, int]:
    """The newline-terminated lines of ``path``, the byte length they cover, and the file size
    (larger when the file ends in a half-written line)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return [], 0, 0
    end = data.rfind(b"\n") + 1
    return data[:end].split(b"\n")[:-1], end, len(data)


def _verify_line(raw: bytes) -> bool | None:
    """Whether the ``sha256`` of a JSON line matches (``None``: the line has none)."""
    at = raw.rfind(_SHA_MARK)
    if at < 0:
        return None
    digest = raw[at + len(_SHA_MARK):]
    if len(digest) != 66 or not digest.endswith(b'"}'):
        return False
    return _sha256(raw[:at] + b"}") == digest[:64].decode("ascii", "replace")


def _json_key(doc: dict) -> RunKey:
    return (str(doc["scenario"]), str(doc["config_hash"]), str(doc["mode"]),
            bool(doc["robust_first_step"]), str(doc["disturbance"]), float(doc["K"]),
            int(doc["T_max"]), int(doc["seed"]))


def _line_numbers(numbers: list[int]) -> str:
    shown = ", ".join(str(n) for n in numbers[:5])
    return shown + (", …" if len(numbers) > 5 else "")


def _warn(message: str) -> None:
    warnings.warn(message, RuntimeWarning, stacklevel=4)


class ResultsStore:
    """The pair ``<prefix>.csv`` / ``<prefix>.jsonl`` of a sweep (module docstring).

    Only one process appends to a store at a time (:meth:`open` takes a lock; the sweep's
    parent process does all writing, workers only return results).
    """

    #: Seconds :meth:`open` waits for another writer's lock before refusing.
    lock_timeout = 5.0

    def __init__(self, prefix: str | Path):
        prefix = Path(prefix)
        if prefix.suffix in (".csv", ".jsonl"):
            prefix = prefix.with_suffix("")
        self.prefix = prefix
        self.csv_path = prefix.with_name(prefix.name + ".csv")
        self.jsonl_path = prefix.with_name(prefix.name + ".jsonl")
        self.ignored_lines = 0
        self._csv_fd: int | None = None
        self._jsonl_fd: int | None = None
        self._reported_tails: set[tuple[Path, int]] = set()

    # ----------------------------------------------------------------- reading
    def records(self) -> dict[RunKey, RunRecord]:
        """Finished runs by key: a valid CSV row whose JSON line is present and vouches for it
        (last valid row of a key wins).

        Half-written, corrupted and unpaired lines are skipped, counted in
        :attr:`ignored_lines` and reported by a ``RuntimeWarning`` naming the file. Raises
        :class:`~stmpc.errors.StmpcError` when either file has another schema.
        """
        self.ignored_lines = 0
        row_sums: dict[RunKey, set[str]] = {}
        for key, doc in self._json_docs():
            row_sums.setdefault(key, set()).add(doc.get("row_sha256", _ANY_ROW))
        return self._csv_records(row_sums)

    def runs(self, keys: Iterable[RunKey] | None = None) -> dict[RunKey, dict]:
        """Full run dictionaries from the JSONL, by key (all, or only ``keys``; last valid
        line of a key wins)."""
        wanted = None if keys is None else set(keys)
        out: dict[RunKey, dict] = {}
        for key, doc in self._json_docs():
            if wanted is None or key in wanted:
                out[key] = doc["run"]
        return out

    def _tail(self, path: Path, end: int, size: int) -> None:
        if size > end:
            self.ignored_lines += 1
            self._reported_tails.add((path, size))
            _warn(f"{path} ends in a half-written line ({size - end} bytes: a write that "
                  "was interrupted or is in progress); it is ignored, and cut off before the "
                  "next append")

    def _check_header(self, lines: list[bytes]) -> None:
        header = next(csv.reader([lines[0].decode("utf-8", "replace")]), [])
        if tuple(header) != COLUMNS:
            raise StmpcError(
                f"{self.csv_path} has columns {header}, expected {list(COLUMNS)}; "
                "it is not a results file of this version: use another results path"
            )

    def _csv_records(self, row_sums: Mapping[RunKey, set[str]]) -> dict[RunKey, RunRecord]:
        lines, end, size = _complete_lines(self.csv_path)
        self._tail(self.csv_path, end, size)
        if not lines:
            return {}
        self._check_header(lines)
        out: dict[RunKey, RunRecord] = {}
        corrupted: list[int] = []
        unpaired: list[int] = []
        for number, raw in enumerate(lines[1:], start=2):
            try:
                values = next(csv.reader([raw.decode()]))
                if len(values) != len(COLUMNS):
                    raise ValueError("wrong number of fields")
                record = RunRecord.from_row(dict(zip(COLUMNS, values, strict=True)))
            except (ValueError, UnicodeDecodeError, StopIteration, KeyError):
                corrupted.append(number)
                continue
            sums = row_sums.get(record.key)
            if sums is None:
                unpaired.append(number)
            elif _ANY_ROW in sums or _sha256(raw) in sums:
                out[record.key] = record
            else:
                corrupted.append(number)
        self.ignored_lines += len(corrupted) + len(unpaired)
        if corrupted:
            _warn(f"{self.csv_path}: {len(corrupted)} corrupted row(s) skipped (line "
                  f"{_line_numbers(corrupted)}); their runs count as not done")
        if unpaired:
            _warn(f"{self.csv_path}: {len(unpaired)} row(s) with no valid JSON line in "
                  f"{self.jsonl_path.name} skipped (line {_line_numbers(unpaired)}; the row or "
                  "its JSON line is corrupted or missing); their runs count as not done")
        return out

    def _json_docs(self) -> Iterator[tuple[RunKey, dict]]:
        lines, end, size = _complete_lines(self.jsonl_path)
        self._tail(self.jsonl_path, end, size)
        corrupted: list[int] = []
        for number, raw in enumerate(lines, start=1):
            verified = _verify_line(raw)
            try:
                if verified is False:
                    raise ValueError("checksum mismatch")
                doc = json.loads(raw)
                if not isinstance(doc, dict):
                    raise ValueError("not an object")
                if verified is None and doc.get("format", 1) == JSONL_FORMAT:
                    raise ValueError("checksum missing")
            except ValueError:  # also UnicodeDecodeError, json.JSONDecodeError
                corrupted.append(number)
                continue
            key = self._schema_key(doc, number)
            yield key, doc
        self.ignored_lines += len(corrupted)
        if corrupted:
            _warn(f"{self.jsonl_path}: {len(corrupted)} corrupted line(s) skipped (line "
                  f"{_line_numbers(corrupted)}); their runs count as not done")

    def _schema_key(self, doc: dict, number: int) -> RunKey:
        """The key of a parsed JSON line; :class:`StmpcError` when it is of another schema."""
        version = doc.get("format", 1)
        missing = [k for k in _JSON_KEYS if k not in doc]
        if version not in (1, JSONL_FORMAT) or missing or not isinstance(doc["run"], dict):
            what = (f"format {version!r}" if version not in (1, JSONL_FORMAT) else
                    f"no field(s) {', '.join(missing)}" if missing else "'run' not an object")
            raise StmpcError(f"{self.jsonl_path} line {number} is not a results line of this "
                             f"version ({what}; expected format {JSONL_FORMAT}); use another "
                             "results path")
        try:
            return _json_key(doc)
        except (TypeError, ValueError) as exc:
            raise StmpcError(f"{self.jsonl_path} line {number} has key fields of another "
                             f"schema ({exc}); use another results path") from None

    # ----------------------------------------------------------------- writing
    def open(self) -> ResultsStore:
        """Lock the store, cut off half-written trailing lines, and open both files for
        appending (a new CSV gets its header).

        Raises :class:`StmpcError` when another process holds the lock for longer than
        :attr:`lock_timeout` s, or when the existing files have another schema.
        """
        if self._jsonl_fd is not None:
            return self
        self.prefix.parent.mkdir(parents=True, exist_ok=True)
        flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_BINARY", 0)
        self._jsonl_fd = os.open(self.jsonl_path, flags, 0o666)
        try:
            self._lock()
            self._check_schema()
            for path in (self.jsonl_path, self.csv_path):
                _, end, size = _complete_lines(path)
                if size > end:
                    if (path, size) not in self._reported_tails:
                        _warn(f"{path}: cut off a half-written last line ({size - end} "
                              "bytes) left by an interrupted write")
                    os.truncate(path, end)
            self._csv_fd = os.open(self.csv_path, flags, 0o666)
            if os.fstat(self._csv_fd).st_size == 0:
                _write_line(self._csv_fd, _csv_line(COLUMNS))
        except BaseException:
            self.close()
            raise
        return self

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # no advisory locks here: the one-writer rule is not checked
            return
        deadline = time.monotonic() + self.lock_timeout
        while True:
            try:
                fcntl.flock(self._jsonl_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                return
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise StmpcError(
                        f"{self.jsonl_path} is being written by another process (another "
                        "sweep with the same results path?); wait for it to end or use "
                        "another results path") from None
                time.sleep(0.05)
            except OSError:  # a filesystem without locks (some network mounts): unchecked
                return

    def _check_schema(self) -> None:
        """Refuse to append to files of another schema (the CSV header, the first JSON line)."""
        lines, _, _ = _complete_lines(self.csv_path)
        if lines:
            self._check_header(lines)
        lines, _, _ = _complete_lines(self.jsonl_path)
        for number, raw in enumerate(lines, start=1):
            try:
                doc = json.loads(raw)
            except ValueError:
                continue
            if isinstance(doc, dict) and _verify_line(raw) is not False:
                self._schema_key(doc, number)
                break

    def append(self, record: RunRecord, run: Mapping[str, Any]) -> None:
        """Append one finished run: its JSON line, then its CSV row (each one ``write``,
        then ``fsync``)."""
        if self._csv_fd is None or self._jsonl_fd is None:
            raise StmpcError("ResultsStore.append before open()")
        row = _csv_line(record.to_row())
        doc: dict[str, Any] = {c: getattr(record, c) for c in KEY_COLUMNS}
        doc["format"] = JSONL_FORMAT
        doc["row_sha256"] = _sha256(row[:-1].encode())
        doc["run"] = run
        body = json.dumps(doc, default=_json_default, allow_nan=True)
        line = f'{body[:-1]}, "sha256": "{_sha256(body.encode())}"}}\n'
        _write_line(self._jsonl_fd, line)
        _write_line(self._csv_fd, row)

    def close(self) -> None:
        """Close the files and release the lock (idempotent)."""
        if self._jsonl_fd is not None:
            # Explicitly: a child process forked meanwhile shares the locked descriptor.
            with contextlib.suppress(ImportError, OSError):
                import fcntl

                fcntl.flock(self._jsonl_fd, fcntl.LOCK_UN)
        for fd in (self._csv_fd, self._jsonl_fd):
            if fd is not None:
                os.close(fd)
        self._csv_fd = self._jsonl_fd = None

    def __enter__(self) -> ResultsStore:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()


def _write_line(fd: int, line: str) -> None:
    """Append ``line`` with one ``write`` (looping only on a short write), then ``fsync``."""
    view = memoryview(line.encode("utf-8"))
    while view:
        view = view[os.write(fd, view):]
    os.fsync(fd)


def _csv_line(values: Iterable[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(list(values))
    return buffer.getvalue()


def sort_records(records: Iterable[RunRecord]) -> list[RunRecord]:
    """Records sorted by key (the order every summary is computed in)."""
    return sorted(records, key=lambda r: r.key)


def write_records_csv(path: str | Path, records: Iterable[RunRecord]) -> None:
    """Write records (sorted by key) as a standalone CSV with the :data:`COLUMNS` header,
    atomically (:func:`stmpc.io.atomic.write_atomic`: the old file or the whole new
    one, whenever the process stops)."""
    from stmpc.io.atomic import write_atomic

    text = _csv_line(COLUMNS) + "".join(_csv_line(r.to_row()) for r in sort_records(records))
    write_atomic(Path(path), text.encode("utf-8"))


def finite_or_none(value: float) -> float | None:
    """``value`` when finite, else ``None`` (for JSON summaries)."""
    return value if math.isfinite(value) else None
