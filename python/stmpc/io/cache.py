"""The disk cache of robust feasible sets: one checksummed JSON entry per model and recursion
version, written atomically, filled once by concurrent processes (a lock file beside it).

A damaged entry (unparsable, failing its checksum, of another model or format) is never read
as valid: a ``RuntimeWarning`` names it, the sets are recomputed and the entry rewritten.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

from stmpc.io.atomic import write_atomic
from stmpc.reach.feasible_sets import SETS_ALGORITHM, FeasibleSets, compute_feasible_sets

__all__ = ["CACHE_LOCK_TIMEOUT", "default_cache_dir", "load_or_compute", "write_atomic"]

#: Longest wait (s) for another process computing the same cache entry before computing it here.
CACHE_LOCK_TIMEOUT = 300.0


def default_cache_dir() -> Path:
    """``$STMPC_CACHE_DIR`` if set, else ``~/.cache/stmpc``."""
    env = os.environ.get("STMPC_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "stmpc"


def _checksum(payload: bytes) -> str:
    """SHA-256 hex digest of ``payload`` (the cache entry's canonical JSON body)."""
    return hashlib.sha256(payload).hexdigest()


def _read_cache(path: Path, model_hash: str, *, warn: bool = True) -> FeasibleSets | None:
    """The sets stored at ``path``, or ``None`` when it is missing or not a valid entry for
    ``model_hash`` (then a ``RuntimeWarning`` names the file and the reason, if ``warn``)."""
    try:
        raw = path.read_bytes()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:
        reason = f"cannot be read ({exc})"
    else:
        try:
            document = json.loads(raw)
            body = json.dumps(document["sets"], sort_keys=True).encode()
            if document.get("checksum") != _checksum(body):
                reason = "fails its checksum (corrupted)"
            elif document["sets"].get("model_hash") != model_hash:
                reason = "belongs to another model"
            else:
                sets = FeasibleSets.from_json(document["sets"])
                sets.from_cache = True
                return sets
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            reason = f"is not a valid cache entry ({type(exc).__name__}: {exc})"
    if warn:
        warnings.warn(f"feasible-set cache file {path} {reason}; recomputing the sets and "
                      "rewriting it", RuntimeWarning, stacklevel=3)
    return None


@contextlib.contextmanager
def _cache_lock(path: Path, timeout: float = CACHE_LOCK_TIMEOUT) -> Iterator[bool]:
    """Hold an advisory lock on ``<path>.lock`` while the entry is computed, so that two
    processes filling one cache compute it once; yields whether the lock is held.

    Without ``fcntl``, when the lock file cannot be created, or after ``timeout`` s, it goes on
    unlocked: :func:`write_atomic` alone keeps the file whole. The lock dies with its process.
    """
    try:
        import fcntl
    except ImportError:
        yield False
        return
    try:
        handle = open(path.with_name(path.name + ".lock"), "a+b")  # noqa: SIM115
    except OSError:
        yield False
        return
    with handle:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                locked = True
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    warnings.warn(f"feasible-set cache file {path} has been locked by another "
                                  f"process for {timeout:.0f} s; computing the sets here too",
                                  RuntimeWarning, stacklevel=4)
                    locked = False
                    break
                time.sleep(0.05)
            except OSError:
                locked = False
                break
        try:
            yield locked
        finally:
            if locked:
                fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def load_or_compute(scenario, cache_dir: Path | str | None = None, *, use_cache: bool = True,
                    progress: Callable[[int], None] | None = None) -> FeasibleSets:
    """The feasible sets of ``scenario``, from the disk cache when a valid entry exists.

    The cache file is ``<cache_dir>/feasible-a<SETS_ALGORITHM>-<model hash>.json`` holding the
    sets and a SHA-256 checksum of them. A file that does not parse, fails its checksum, has
    another format or belongs to another model is never read as valid: a ``RuntimeWarning``
    names it and the sets are recomputed and the file rewritten (:func:`write_atomic`).
    Processes filling the same entry at once wait for the first one (a lock file beside it) and
    then load its result. When the folder cannot be written the sets are returned uncached,
    with a warning. Sets whose computation read a failed set operation the safe way
    (``sets.faults``, sound but smaller) are returned and not cached.
    """
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    model_hash = scenario.model_hash()
    path = directory / f"feasible-a{SETS_ALGORITHM}-{model_hash[:32]}.json"
    if not use_cache:
        return compute_feasible_sets(scenario, progress=progress)
    sets = _read_cache(path, model_hash)
    if sets is not None:
        return sets
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        warnings.warn(f"feasible-set cache folder {directory} cannot be created ({exc}); "
                      "computing the sets without caching them", RuntimeWarning, stacklevel=2)
        return compute_feasible_sets(scenario, progress=progress)
    with _cache_lock(path):
        sets = _read_cache(path, model_hash, warn=False)  # written meanwhile by another process
        if sets is not None:
            return sets
        sets = compute_feasible_sets(scenario, progress=progress)
        if sets.faults:  # sound but smaller than they should be: recomputed next time
            return sets
        body_doc = sets.to_json()
        body = json.dumps(body_doc, sort_keys=True).encode()
        try:
            write_atomic(path, json.dumps({"checksum": _checksum(body), "sets": body_doc})
                         .encode())
        except OSError as exc:
            warnings.warn(f"feasible-set cache file {path} cannot be written ({exc}); "
                          "the sets are used without caching them", RuntimeWarning, stacklevel=2)
    return sets
