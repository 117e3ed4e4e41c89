"""The feasible-set cache under faults: damaged entries are reported (a warning naming the
file), rebuilt and load cleanly afterwards; interrupted writes leave the old file; racing
writers and racing processes on an empty cache never leave a damaged file."""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pytest

from stmpc.io import atomic
from stmpc.io.atomic import write_atomic
from stmpc.io.cache import _checksum, load_or_compute

DRONE_FILE = Path(__file__).resolve().parents[2] / "scenarios" / "drone.toml"


def digest(sets) -> str:
    """What two sets must share to be the same: every member of every ``(t, I)``."""
    return hashlib.sha256(json.dumps(sets.to_json()["sets"], sort_keys=True).encode()).hexdigest()


@pytest.fixture(scope="module")
def reference(drone, tmp_path_factory):
    """The drone's sets, its cache file name and the file's valid bytes."""
    directory = tmp_path_factory.mktemp("cache-reference")
    sets = load_or_compute(drone, directory)
    (path,) = directory.glob("feasible-*.json")
    return sets, path.name, path.read_bytes()


def load_quietly(scenario, directory):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sets = load_or_compute(scenario, directory)
    return sets, [str(w.message) for w in caught]


def resigned(document: dict) -> bytes:
    """``document`` with a checksum that matches its (edited) body."""
    body = json.dumps(document["sets"], sort_keys=True).encode()
    return json.dumps({"checksum": _checksum(body), "sets": document["sets"]}).encode()


def damage(kind: str, valid: bytes) -> bytes:
    document = json.loads(valid)
    if kind == "truncated":
        return valid[: len(valid) // 2]
    if kind == "empty":
        return b""
    if kind == "binary":
        return bytes(range(256)) * 8
    if kind == "edited number":  # still valid JSON: only the checksum sees it
        document["sets"]["sets"][3]["members"][0]["b"][0] += 1e-9
        return json.dumps(document).encode()
    if kind == "no checksum":
        return json.dumps({"sets": document["sets"]}).encode()
    if kind == "other format":
        document["sets"]["format"] = 99
        return resigned(document)
    if kind == "not an object":
        return b"[1, 2, 3]"
    if kind == "malformed members":  # a consistent checksum over nonsense
        document["sets"]["sets"][0]["members"][0]["A"] = "oops"
        return resigned(document)
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["truncated", "empty", "binary", "edited number", "no checksum",
                                  "other format", "not an object", "malformed members"])
def test_a_damaged_entry_is_reported_rebuilt_and_loads_afterwards(drone, reference, tmp_path,
                                                                  kind):
    sets, name, valid = reference
    path = tmp_path / name
    path.write_bytes(damage(kind, valid))
    with pytest.warns(RuntimeWarning, match=re.escape(str(path)) + ".*recomputing"):
        rebuilt = load_or_compute(drone, tmp_path)
    assert not rebuilt.from_cache and digest(rebuilt) == digest(sets)
    again, messages = load_quietly(drone, tmp_path)
    assert again.from_cache and digest(again) == digest(sets) and messages == []


def test_an_entry_of_another_model_at_the_path_is_not_used(drone, planar, reference, tmp_path):
    sets, name, _ = reference
    load_or_compute(planar, tmp_path)
    (planar_file,) = tmp_path.glob("feasible-*.json")
    planar_file.rename(tmp_path / name)
    with pytest.warns(RuntimeWarning, match=re.escape(str(tmp_path / name)) + ".*another model"):
        rebuilt = load_or_compute(drone, tmp_path)
    assert digest(rebuilt) == digest(sets)


def test_an_unusable_cache_folder_warns_and_computes_uncached(drone, reference, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    with pytest.warns(RuntimeWarning, match=re.escape(str(blocker / "cache")) + ".*without"):
        sets = load_or_compute(drone, blocker / "cache")
    assert not sets.from_cache and digest(sets) == digest(reference[0])


def test_an_interrupted_write_keeps_the_old_file_and_no_temp_file(tmp_path, monkeypatch):
    path = tmp_path / "entry.json"
    write_atomic(path, b"old")

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, b"new" * 1000)
    monkeypatch.undo()
    assert path.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["entry.json"]
    assert (path.stat().st_mode & 0o777) == 0o666 & ~_current_umask()


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


WRITER = textwrap.dedent("""
    import sys
    from pathlib import Path
    from stmpc.io.atomic import write_atomic
    path, fill, size, count = sys.argv[1:]
    for i in range(int(count)):
        write_atomic(Path(path), fill.encode() * int(size))
""")


def test_racing_writers_never_show_a_reader_a_partial_file(tmp_path):
    path = tmp_path / "entry.json"
    payloads = {b"A" * 300_000, b"B" * 200_000}
    write_atomic(path, b"A" * 300_000)
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, str(path), fill, str(size), "150"])
               for fill, size in (("A", 300_000), ("B", 200_000))]
    reads = 0
    try:
        while any(w.poll() is None for w in writers):
            assert path.read_bytes() in payloads
            reads += 1
    finally:
        for w in writers:
            w.wait(timeout=60)
    assert [w.returncode for w in writers] == [0, 0] and reads > 10
    assert path.read_bytes() in payloads
    assert [p.name for p in tmp_path.iterdir()] == ["entry.json"]


LOADER = textwrap.dedent("""
    import hashlib, json, sys, time
    from pathlib import Path
    from stmpc.io.scenario_file import load_scenario
    from stmpc.io.cache import load_or_compute
    scenario = load_scenario(sys.argv[1])
    go = Path(sys.argv[3])
    while not go.exists():
        time.sleep(0.002)
    start = time.time()
    sets = load_or_compute(scenario, sys.argv[2])
    body = json.dumps(sets.to_json()["sets"], sort_keys=True).encode()
    print(json.dumps({"digest": hashlib.sha256(body).hexdigest(), "cached": sets.from_cache,
                      "start": start, "end": time.time()}))
""")


def test_two_processes_filling_an_empty_cache_compute_once_and_agree(drone, reference,
                                                                     tmp_path):
    cache, go = tmp_path / "cache", tmp_path / "go"
    env = {**os.environ, "STMPC_CACHE_DIR": str(cache), "PYTHONWARNINGS": "error"}
    procs = [subprocess.Popen([sys.executable, "-c", LOADER, str(DRONE_FILE), str(cache), str(go)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
             for _ in range(2)]
    time.sleep(1.5)  # both past their imports, polling for the start signal
    go.touch()
    outputs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [err.decode() for _, err in outputs]
    results = [json.loads(out) for out, _ in outputs]
    assert {r["digest"] for r in results} == {digest(reference[0])}
    assert max(r["start"] for r in results) < min(r["end"] for r in results)  # they raced
    assert sorted(r["cached"] for r in results) == [False, True]  # the second one waited
    after, messages = load_quietly(drone, cache)
    assert after.from_cache and digest(after) == digest(reference[0]) and messages == []
    assert sorted(p.name for p in cache.iterdir()) == [reference[1], reference[1] + ".lock"]
