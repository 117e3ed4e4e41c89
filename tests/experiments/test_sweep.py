"""The sweep runner: resume, determinism across executors and worker counts, the exported
CSV's schema, a run missing from the database, failures, the command-line entry, and the
per-cell summary."""

from __future__ import annotations

import csv
import sqlite3
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from stmpc.cli.sweep import sweep_main
from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.experiments.grid import Cell, Sweep, config_hash
from stmpc.experiments.summary import summarize_cells
from stmpc.experiments.sweep import run_sweep
from stmpc.io.cache import load_or_compute
from stmpc.io.results_db import COLUMNS, ResultsStore, RunRecord, export_csv

DRONE_FILE = Path(__file__).resolve().parents[2] / "scenarios" / "drone.toml"
TIMING_KEYS = ("wall_time", "plan_times", "trigger_compute_times")


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory, drone):
    """A feasible-set cache holding the drone's sets (computed once for this module)."""
    directory = tmp_path_factory.mktemp("stmpc-cache")
    load_or_compute(drone, directory)
    return directory


def small_sweep(seeds=range(4)) -> Sweep:
    """Two thresholds in both controller modes, plus the open-loop baseline."""
    cells = [Cell(K, 5, "self_triggered", robust) for robust in (True, False)
             for K in (0.3, 0.05)]
    cells.append(Cell(0.15, 20, "open_loop", True))
    return Sweep(tuple(cells), tuple(seeds))


def untimed(records):
    return [replace(r, wall_time=0.0) for r in records]


def untimed_run(run: dict) -> dict:
    return {k: v for k, v in run.items() if k not in TIMING_KEYS}


@pytest.fixture(scope="module")
def reference(drone, cache_dir):
    """The small sweep run uninterrupted in this process (``workers=1``)."""
    return run_sweep(drone, small_sweep(), workers=1, cache_dir=cache_dir, keep_runs=True)


def test_records_agree_with_a_direct_run_and_the_schema(drone, cache_dir, reference, tmp_path):
    assert len(reference.records) == len(small_sweep()) == 20
    assert reference.computed == 20 and reference.resumed == 0 and not reference.failures
    settings = replace(drone.controller, K=0.05, T_max=5, robust_first_step=False)
    direct = SelfTriggeredController(drone, settings, cache_dir=cache_dir).run(
        RunOptions("uniform", 2))
    (record,) = [r for r in reference.records
                 if (r.K, r.robust_first_step, r.seed, r.mode) == (0.05, False, 2,
                                                                   "self_triggered")]
    assert (record.samples, record.cost, record.robustness, record.satisfied) == (
        direct.samples, direct.cost, direct.robustness, direct.satisfied)
    assert record.mean_interval == direct.mean_interval
    assert record.config_hash == config_hash(drone) and record.scenario == "drone"
    np.testing.assert_array_equal(reference.runs[record.key]["states"], direct.states)

    run_sweep(drone, small_sweep(), results=tmp_path / "runs", workers=1, cache_dir=cache_dir)
    assert export_csv(tmp_path / "runs.sqlite", tmp_path / "runs.csv") == 20
    with open(tmp_path / "runs.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 20
    for row in rows:
        parsed = RunRecord.from_row(row)
        assert row["robust_first_step"] in ("True", "False")
        assert row["satisfied"] == str(parsed.robustness >= 0)
        assert all(item.split(":")[1].isdigit() for item in filter(None,
                                                                   row["events"].split(";")))
    open_loop = [r for r in rows if r["mode"] == "open_loop"]
    assert {r["samples"] for r in open_loop} == {"1"}
    assert {r["mean_interval"] for r in open_loop} == {"20.0"}


def test_resume_skips_finished_runs_and_equals_an_uninterrupted_sweep(drone, cache_dir,
                                                                       reference, tmp_path):
    prefix = tmp_path / "runs"
    first = run_sweep(drone, small_sweep(range(2)), results=prefix, workers=1,
                      cache_dir=cache_dir)
    assert first.computed == 10
    before = {r.key: r for r in ResultsStore(prefix).records().values()}
    full = run_sweep(drone, small_sweep(), results=prefix, workers=2, cache_dir=cache_dir,
                     keep_runs=True)
    assert (full.resumed, full.computed) == (10, 10)
    assert untimed(full.records) == untimed(reference.records)
    stored = ResultsStore(prefix).records()
    for key, record in before.items():
        assert stored[key].wall_time == record.wall_time  # not run again
    assert len(stored) == 20
    for key, run in full.runs.items():
        assert untimed_run(run) == untimed_run(reference.runs[key])
    again = run_sweep(drone, small_sweep(), results=prefix, workers=2, cache_dir=cache_dir)
    assert (again.resumed, again.computed) == (20, 0)


def test_same_rows_with_one_and_two_workers_and_any_chunking(drone, cache_dir, reference,
                                                             tmp_path):
    two = run_sweep(drone, small_sweep(), results=tmp_path / "two", workers=2, chunk_size=1,
                    cache_dir=cache_dir)
    assert untimed(two.records) == untimed(reference.records)
    rows = sorted(tuple(r.to_row()[:-1]) for r in ResultsStore(tmp_path / "two").records()
                  .values())
    assert rows == sorted(tuple(r.to_row()[:-1]) for r in reference.records)


def test_a_run_missing_from_the_database_is_redone(drone, cache_dir, reference, tmp_path):
    path = tmp_path / "runs.sqlite"
    run_sweep(drone, small_sweep(), results=path, workers=1, cache_dir=cache_dir)
    with sqlite3.connect(path) as db:  # as if killed before the last run's commit
        db.execute("DELETE FROM runs WHERE mode = 'open_loop' AND seed = 3")
    db.close()
    store = ResultsStore(path)
    assert len(store.records()) == 19
    resumed = run_sweep(drone, small_sweep(), results=path, workers=1, cache_dir=cache_dir,
                        keep_runs=True)
    assert (resumed.resumed, resumed.computed) == (19, 1)
    assert untimed(resumed.records) == untimed(reference.records)
    assert store.count() == 20
    for key, run in store.runs().items():
        assert untimed_run(run) == untimed_run(reference.runs[key])


def test_dask_local_cluster_executor_gives_the_same_records(drone, cache_dir, reference):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        outcome = run_sweep(drone, small_sweep(), executor=client.get_executor(),
                            cache_dir=cache_dir, chunk_size=3, keep_runs=True)
    assert untimed(outcome.records) == untimed(reference.records)
    for key, run in outcome.runs.items():
        assert untimed_run(run) == untimed_run(reference.runs[key])


def test_failed_run_is_reported_not_written_and_retried(drone, cache_dir, tmp_path,
                                                        monkeypatch):
    original = SelfTriggeredController.run

    def flaky(self, options=None):
        if options.seed == 1:
            raise RuntimeError("simulated crash")
        return original(self, options)

    sweep = Sweep((Cell(0.3, 5),), (0, 1, 2))
    monkeypatch.setattr(SelfTriggeredController, "run", flaky)
    out = run_sweep(drone, sweep, results=tmp_path / "runs", workers=1, cache_dir=cache_dir)
    assert [f.key[-1] for f in out.failures] == [1]
    assert "simulated crash" in out.failures[0].error
    assert [r.seed for r in out.records] == [0, 2]
    monkeypatch.setattr(SelfTriggeredController, "run", original)
    again = run_sweep(drone, sweep, results=tmp_path / "runs", workers=1, cache_dir=cache_dir)
    assert (again.resumed, again.computed, again.failures) == (2, 1, [])


def test_interrupted_sweep_keeps_the_runs_finished_before(drone, cache_dir, reference, tmp_path,
                                                          monkeypatch):
    original = SelfTriggeredController.run

    def interrupted(self, options=None):
        if options.seed == 2:
            raise KeyboardInterrupt
        return original(self, options)

    monkeypatch.setattr(SelfTriggeredController, "run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(drone, small_sweep(), results=tmp_path / "runs", workers=1,
                  cache_dir=cache_dir)
    kept = ResultsStore(tmp_path / "runs").records()
    assert sorted(r.seed for r in kept.values()) == [0, 1]  # seeds 0, 1 of the first cell
    monkeypatch.setattr(SelfTriggeredController, "run", original)
    done = run_sweep(drone, small_sweep(), results=tmp_path / "runs", workers=1,
                     cache_dir=cache_dir)
    assert (done.resumed, done.computed) == (2, 18)
    assert untimed(done.records) == untimed(reference.records)


def test_config_hash_follows_what_runs_depend_on(drone):
    assert config_hash(drone) == config_hash(replace(drone))
    assert config_hash(replace(drone, x0=np.array([7.0, 0.0]))) != config_hash(drone)
    assert config_hash(drone.with_settings(gap=1e-3)) != config_hash(drone)
    assert config_hash(drone.with_settings(K=0.9, T_max=2)) == config_hash(drone)  # in the key


def test_grid_is_the_full_product_without_duplicates():
    sweep = Sweep.grid([0.1, 0.2, 0.1], [5, 10], [3, 3, 4], modes=("self_triggered", "periodic"),
                       robust_first_step=(True, False))
    assert len(sweep.cells) == 2 * 2 * 2 * 2 and sweep.seeds == (3, 4) and len(sweep) == 32


def test_summary_by_cell_is_hand_checkable():
    def rec(seed, samples, mean_interval, cost, rho, events=""):
        return RunRecord("drone", "h", "self_triggered", True, 0.3, 5, seed, "uniform", samples,
                         mean_interval, cost, rho, rho >= 0, events, 0.0)

    records = [rec(1, 4, 5.0, 1.0, 0.2), rec(0, 5, 4.0, 2.0, -0.1, "infeasible:2"),
               rec(2, 6, 20 / 6, 3.0, 0.3, "infeasible:1;violation:1")]
    (cell,) = summarize_cells(records)
    assert cell["runs"] == 3
    assert cell["mean_interval"] == pytest.approx((5.0 + 4.0 + 20 / 6) / 3)
    assert cell["samples"] == 5.0 and cell["mean_cost"] == 2.0
    assert cell["std_cost"] == pytest.approx(np.sqrt(2 / 3))
    assert cell["satisfaction_rate"] == pytest.approx(2 / 3)
    assert cell["min_robustness"] == -0.1
    assert cell["events"] == "infeasible:3;violation:1" and cell["runs_with_infeasible"] == 2


def test_sweep_main_writes_results_and_prints_the_summary(cache_dir, tmp_path, capsys):
    code = sweep_main([str(DRONE_FILE), "--K", "0.3", "--T-max", "5,10", "--runs", "2",
                       "--robust-first-step", "both", "--workers", "1", "--out",
                       str(tmp_path / "cli"), "--cache-dir", str(cache_dir), "--no-progress"])
    assert code == 0
    out = capsys.readouterr().out
    assert out.count("| self_triggered |") == 4
    assert "8 runs simulated, 0 resumed, 0 failed" in out
    assert len(ResultsStore(tmp_path / "cli").records()) == 8
