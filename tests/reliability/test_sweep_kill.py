"""Real `stmpc sweep` processes stopped mid-sweep (SIGKILL, Ctrl-C to the process group,
SIGTERM, a killed worker) and started again: the final records equal an uninterrupted sweep of
the same seeds in every column but wall_time, the database passes SQLite's integrity check, no
finished run is redone, and no worker process outlives its sweep."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path

import pytest

from stmpc.cli.sweep import sweep_main
from stmpc.errors import StmpcError
from stmpc.experiments.grid import Sweep
from stmpc.experiments.sweep import run_sweep
from stmpc.io.cache import load_or_compute
from stmpc.io.results_db import ResultsStore

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="reads worker processes from /proc")

DRONE_FILE = Path(__file__).resolve().parents[2] / "scenarios" / "drone.toml"
RUNS = 60
TIMING_KEYS = ("wall_time", "plan_times", "trigger_compute_times")


def sweep_args(runs: int = RUNS) -> list[str]:
    return ["--K", "0.3", "--T-max", "5", "--runs", str(runs), "--seed", "0", "--workers", "2",
            "--no-progress"]


@pytest.fixture(scope="module")
def cache_dir(drone, tmp_path_factory):
    directory = tmp_path_factory.mktemp("kill-cache")
    load_or_compute(drone, directory)
    return directory


@pytest.fixture(scope="module")
def reference(drone, cache_dir):
    """The same sweep, uninterrupted, in this process."""
    return run_sweep(drone, Sweep.grid([0.3], [5], range(RUNS)), workers=1,
                     cache_dir=cache_dir, keep_runs=True)


@pytest.fixture
def launch(tmp_path):
    """Start ``stmpc sweep`` in a session of its own; whatever is left is killed at the end."""
    started: list[subprocess.Popen] = []

    def start(prefix: Path, cache: Path, runs: int = RUNS) -> subprocess.Popen:
        env = {**os.environ, "STMPC_CACHE_DIR": str(cache)}
        proc = subprocess.Popen(
            [sys.executable, "-m", "stmpc", "sweep", str(DRONE_FILE), *sweep_args(runs),
             "--out", str(prefix), "--cache-dir", str(cache)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path, env=env,
            start_new_session=True)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()


def rows(prefix: Path) -> int:
    """Runs committed so far (read beside the running sweep)."""
    return ResultsStore(prefix).count()


def wait_for_rows(proc: subprocess.Popen, prefix: Path, count: int) -> list[int]:
    """Poll until the database has ``count`` runs; return the sweep's worker pids."""
    deadline = time.monotonic() + 60
    while rows(prefix) < count:
        if proc.poll() is not None:
            pytest.fail(f"sweep ended early ({proc.returncode}): {proc.communicate()[1]!r}")
        assert time.monotonic() < deadline, "no progress"
        time.sleep(0.005)
    children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
    return [int(pid) for pid in children.read_text().split()]


def assert_gone(pids: list[int], timeout: float = 5.0) -> None:
    """Every pid has exited (gone, or a zombie waiting to be reaped)."""
    deadline = time.monotonic() + timeout
    for pid in pids:
        while True:
            try:
                state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except (FileNotFoundError, ProcessLookupError):
                break
            if state in ("Z", "X"):
                break
            assert time.monotonic() < deadline, f"worker {pid} outlived its sweep"
            time.sleep(0.02)


def kept(prefix: Path) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a database left by SIGKILL reads back quietly
        return ResultsStore(prefix).records()


def untimed(records):
    return sorted((replace(r, wall_time=0.0) for r in records), key=lambda r: r.key)


def assert_complete_and_unique(prefix: Path, reference) -> None:
    store = ResultsStore(prefix)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a finished store reads back without any complaint
        final = store.records()
        runs = store.runs()
    assert untimed(final.values()) == untimed(reference.records)
    assert store.count() == RUNS  # one row per key (the primary key)
    with sqlite3.connect(store.path) as db:
        assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    db.close()
    for key, run in runs.items():
        expected = reference.runs[key]
        assert {k: v for k, v in run.items() if k not in TIMING_KEYS} == \
            {k: v for k, v in expected.items() if k not in TIMING_KEYS}


def finish(launch, prefix: Path, cache: Path, before: dict) -> None:
    """Restart the sweep; it must redo exactly the runs missing, and keep the others as they
    were (same wall_time: not run again)."""
    proc = launch(prefix, cache)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()
    assert f"{RUNS - len(before)} runs simulated, {len(before)} resumed, 0 failed" in out.decode()
    after = kept(prefix)
    for key, record in before.items():
        assert after[key] == record


def test_sigkill_twice_then_resume_loses_and_repeats_nothing(launch, tmp_path, cache_dir,
                                                             reference):
    prefix = tmp_path / "runs"
    before: dict = {}
    for extra in (5, 10):
        proc = launch(prefix, cache_dir)
        workers = wait_for_rows(proc, prefix, len(before) + extra)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
        assert proc.returncode == -signal.SIGKILL and len(workers) == 2
        assert_gone(workers)
        now = kept(prefix)
        assert len(before) < len(now) < RUNS  # stopped mid-sweep, after some progress
        for key, record in before.items():
            assert now[key] == record
        before = now
    finish(launch, prefix, cache_dir, before)
    assert_complete_and_unique(prefix, reference)


@pytest.mark.parametrize(("signum", "to_group", "code"), [
    (signal.SIGINT, True, 130),    # Ctrl-C in a terminal: the whole process group gets it
    (signal.SIGTERM, False, 143),  # kill <pid>, a batch scheduler
])
def test_interrupt_stops_cleanly_with_one_line_and_resumes(launch, tmp_path, cache_dir,
                                                           reference, signum, to_group, code):
    prefix = tmp_path / "runs"
    proc = launch(prefix, cache_dir)
    workers = wait_for_rows(proc, prefix, 5)
    if to_group:
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == code
    before = kept(prefix)
    assert 5 <= len(before) < RUNS
    assert err.decode() == f"interrupted; {len(before)} runs kept, resume with the same command\n"
    assert out == b""
    assert_gone(workers)
    finish(launch, prefix, cache_dir, before)
    assert_complete_and_unique(prefix, reference)


def test_a_killed_worker_is_replaced_and_its_runs_done(launch, tmp_path, cache_dir, reference):
    prefix = tmp_path / "runs"
    proc = launch(prefix, cache_dir)
    workers = wait_for_rows(proc, prefix, 5)
    os.kill(workers[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()
    assert "worker process died" in err.decode() and "Traceback" not in err.decode()
    assert f"{RUNS} runs simulated, 0 resumed, 0 failed" in out.decode()
    assert_complete_and_unique(prefix, reference)


def test_two_sweeps_filling_one_empty_cache_both_succeed(launch, tmp_path, reference):
    cache = tmp_path / "shared-cache"
    procs = [launch(tmp_path / name, cache, runs=6) for name in ("one", "two")]
    for proc in procs:
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err.decode()
        assert "Warning" not in err.decode()
    expected = untimed(r for r in reference.records if r.seed < 6)
    for name in ("one", "two"):
        assert untimed(kept(tmp_path / name).values()) == expected
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_or_compute(reference_scenario(), cache).from_cache


def reference_scenario():
    from stmpc.io.scenario_file import load_scenario

    return load_scenario(DRONE_FILE)


def test_a_second_sweep_on_the_same_results_is_refused(cache_dir, tmp_path, monkeypatch):
    monkeypatch.setattr(ResultsStore, "lock_timeout", 0.1)
    prefix = tmp_path / "runs"
    holder = ResultsStore(prefix).open()  # a sweep writing this database
    try:
        with pytest.raises(StmpcError, match="another process"):
            sweep_main([str(DRONE_FILE), *sweep_args(2), "--workers", "1", "--out", str(prefix),
                        "--cache-dir", str(cache_dir)])
    finally:
        holder.close()
    assert rows(prefix) == 0
