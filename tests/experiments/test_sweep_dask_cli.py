"""stmpc sweep on Dask from the command line: a real LocalCluster gives the serial records."""

from __future__ import annotations

from dataclasses import replace

import pytest

from stmpc.cli import main
from stmpc.errors import StmpcError
from stmpc.experiments import cluster
from stmpc.io.cache import load_or_compute
from stmpc.io.results_db import ResultsStore

distributed = pytest.importorskip("distributed")

ARGS = ["sweep", "drone", "--K", "0.3,0.05", "--T-max", "5", "--runs", "2",
        "--robust-first-step", "both", "--no-progress"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory, drone):
    directory = tmp_path_factory.mktemp("stmpc-cache")
    load_or_compute(drone, directory)
    return directory


def _records(prefix):
    return {k: replace(r, wall_time=0.0) for k, r in ResultsStore(prefix).records().items()}


@pytest.fixture(scope="module")
def serial(cache, tmp_path_factory):
    prefix = tmp_path_factory.mktemp("serial") / "sweep"
    assert main([*ARGS, "--workers", "1", "--out", str(prefix), "--cache-dir", str(cache)]) == 0
    records = _records(prefix)
    assert len(records) == 8
    return records


def test_dask_local_cluster_gives_the_serial_records(serial, cache, tmp_path, capsys):
    prefix = tmp_path / "dask"
    assert main([*ARGS, "--dask-local", "2", "--out", str(prefix),
                 "--cache-dir", str(cache)]) == 0
    assert "8 runs simulated, 0 resumed, 0 failed" in capsys.readouterr().out
    assert _records(prefix) == serial


@pytest.mark.slow
def test_dask_scheduler_address_gives_the_serial_records(serial, cache, tmp_path):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as running:
        prefix = tmp_path / "remote"
        assert main([*ARGS, "--dask-scheduler", running.scheduler_address, "--out",
                     str(prefix), "--cache-dir", str(cache)]) == 0
        with distributed.Client(running) as client:  # the cluster is left running
            assert len(client.scheduler_info()["workers"]) == 2
    assert _records(prefix) == serial


def test_unreachable_scheduler_and_conflicting_flags(monkeypatch, capsys):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1.0)
    assert main([*ARGS, "--dask-scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*ARGS, "--dask-scheduler", "tcp://127.0.0.1:9", "--dask-local", "2"])
    with pytest.raises(StmpcError, match="not both"), cluster.dask_executor("tcp://x:1", 2):
        pass
    with cluster.dask_executor() as nothing:
        assert nothing is None
