"""Results files of a sweep: one tidy CSV row per run and one JSON line per full run.

A results *store* is a pair of files sharing a prefix, ``<prefix>.csv`` and ``<prefix>.jsonl``.
The CSV has the columns :data:`COLUMNS` (one row per run, numbers written with ``repr`` so
they read back bit for bit); the JSONL holds, per run, the key columns and the run's full
dictionary (:meth:`stmpc.control.results.RunResult.to_dict`: states, inputs, trigger times,
events, …).

Crash safety: each line is written whole, then flushed and ``fsync``-ed; the JSON line of a run
is written before its CSV row, and a run counts as done only when both are present. A trailing
line without its newline (a run killed while writing) is ignored on reading and cut off before
the next append. Readers keep the last line of a key, so a run written twice is counted once.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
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


def _complete_lines(path: Path) -> tuple[list[bytes], int]:
    """The newline-terminated lines of ``path`` and the byte length they cover."""
    if not path.exists():
        return [], 0
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    return data[:end].splitlines(), end


class ResultsStore:
    """The pair ``<prefix>.csv`` / ``<prefix>.jsonl`` of a sweep (module docstring).

    Only one process should append to a store at a time (the sweep's parent process does all
    writing; workers only return results).
    """

    def __init__(self, prefix: str | Path):
        prefix = Path(prefix)
        if prefix.suffix in (".csv", ".jsonl"):
            prefix = prefix.with_suffix("")
        self.prefix = prefix
        self.csv_path = prefix.with_name(prefix.name + ".csv")
        self.jsonl_path = prefix.with_name(prefix.name + ".jsonl")
        self.ignored_lines = 0
        self._csv = None
        self._jsonl = None

    # ----------------------------------------------------------------- reading
    def records(self) -> dict[RunKey, RunRecord]:
        """Finished runs by key: a valid CSV row *and* a valid JSON line (last one wins).

        Malformed or half-written lines are skipped and counted in :attr:`ignored_lines`.
        Raises :class:`~stmpc.errors.StmpcError` when the CSV header is not :data:`COLUMNS`.
        """
        self.ignored_lines = 0
        rows = self._csv_records()
        have_run = set(self._json_keys())
        return {key: rec for key, rec in rows.items() if key in have_run}

    def runs(self, keys: Iterable[RunKey] | None = None) -> dict[RunKey, dict]:
        """Full run dictionaries from the JSONL, by key (all, or only ``keys``)."""
        wanted = None if keys is None else set(keys)
        out: dict[RunKey, dict] = {}
        for key, doc in self._json_docs():
            if wanted is None or key in wanted:
                out[key] = doc["run"]
        return out

    def _csv_records(self) -> dict[RunKey, RunRecord]:
        lines, _ = _complete_lines(self.csv_path)
        if not lines:
            return {}
        header = next(csv.reader([lines[0].decode()]))
        if tuple(header) != COLUMNS:
            raise StmpcError(
                f"{self.csv_path} has columns {header}, expected {list(COLUMNS)}; "
                "use another results path"
            )
        out: dict[RunKey, RunRecord] = {}
        for raw in lines[1:]:
            try:
                values = next(csv.reader([raw.decode()]))
                if len(values) != len(COLUMNS):
                    raise ValueError("wrong number of fields")
                record = RunRecord.from_row(dict(zip(COLUMNS, values, strict=True)))
            except (ValueError, UnicodeDecodeError, StopIteration, KeyError):
                self.ignored_lines += 1
                continue
            out[record.key] = record
        return out

    def _json_docs(self) -> Iterator[tuple[RunKey, dict]]:
        lines, _ = _complete_lines(self.jsonl_path)
        for raw in lines:
            try:
                doc = json.loads(raw)
                key = (str(doc["scenario"]), str(doc["config_hash"]), str(doc["mode"]),
                       bool(doc["robust_first_step"]), str(doc["disturbance"]),
                       float(doc["K"]), int(doc["T_max"]), int(doc["seed"]))
                if not isinstance(doc["run"], dict):
                    raise ValueError("run is not an object")
            except (ValueError, KeyError, TypeError):
                self.ignored_lines += 1
                continue
            yield key, doc

    def _json_keys(self) -> Iterator[RunKey]:
        for key, _ in self._json_docs():
            yield key

    # ----------------------------------------------------------------- writing
    def open(self) -> ResultsStore:
        """Open both files for appending, first cutting off a half-written trailing line;
        writes the CSV header to a new file."""
        self.prefix.parent.mkdir(parents=True, exist_ok=True)
        for path in (self.csv_path, self.jsonl_path):
            _, end = _complete_lines(path)
            if path.exists() and path.stat().st_size != end:
                os.truncate(path, end)
        new_csv = not self.csv_path.exists() or self.csv_path.stat().st_size == 0
        self._jsonl = open(self.jsonl_path, "a", encoding="utf-8")  # noqa: SIM115
        self._csv = open(self.csv_path, "a", encoding="utf-8", newline="")  # noqa: SIM115
        if new_csv:
            self._write(self._csv, _csv_line(COLUMNS))
        return self

    def append(self, record: RunRecord, run: Mapping[str, Any]) -> None:
        """Append one finished run: its JSON line, then its CSV row (each flushed, fsync-ed)."""
        if self._csv is None or self._jsonl is None:
            raise StmpcError("ResultsStore.append before open()")
        doc = {c: getattr(record, c) for c in KEY_COLUMNS}
        doc["run"] = run
        line = json.dumps(doc, default=_json_default, allow_nan=True) + "\n"
        self._write(self._jsonl, line)
        self._write(self._csv, _csv_line(record.to_row()))

    def close(self) -> None:
        """Close the files (idempotent)."""
        for handle in (self._csv, self._jsonl):
            if handle is not None:
                handle.close()
        self._csv = self._jsonl = None

    def __enter__(self) -> ResultsStore:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    @staticmethod
    def _write(handle, line: str) -> None:
        handle.write(line)
        handle.flush()
        os.fsync(handle.fileno())


def _csv_line(values: Iterable[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(list(values))
    return buffer.getvalue()


def sort_records(records: Iterable[RunRecord]) -> list[RunRecord]:
    """Records sorted by key (the order every summary is computed in)."""
    return sorted(records, key=lambda r: r.key)


def write_records_csv(path: str | Path, records: Iterable[RunRecord]) -> None:
    """Write records (sorted by key) as a standalone CSV with the :data:`COLUMNS` header."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(COLUMNS)
        for record in sort_records(records):
            writer.writerow(record.to_row())


def finite_or_none(value: float) -> float | None:
    """``value`` when finite, else ``None`` (for JSON summaries)."""
    return value if math.isfinite(value) else None
