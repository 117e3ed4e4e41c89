"""A sweep of closed-loop drone runs on a Dask LocalCluster, checked against a serial sweep.

Two thresholds K, both controller modes (with and without the robust first step) and a few
seeds, run on a ``distributed.LocalCluster`` of two worker processes through its
``concurrent.futures`` executor, then again in this process; the records agree bit for bit
(every column but the wall time). Needs ``pip install "stmpc[dask]"``. The same from the
command line::

    stmpc sweep drone --K 0.05,0.3 --robust-first-step both --runs 4 --dask-local 2

Run::

    python examples/dask_sweep.py [--workers 2] [--runs 4]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from dask.distributed import Client, LocalCluster

from stmpc import load_problem
from stmpc.experiments.grid import Sweep
from stmpc.experiments.summary import format_summary_table, summarize_cells
from stmpc.experiments.sweep import run_sweep


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="A small sweep on a Dask LocalCluster.")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    parser.add_argument("--runs", type=int, default=4, help="seeds per cell")
    args = parser.parse_args(argv)

    drone = load_problem("drone")
    sweep = Sweep.grid([0.05, 0.3], [5], range(args.runs), robust_first_step=(True, False))
    start = time.perf_counter()
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        on_dask = run_sweep(drone, sweep, executor=client.get_executor(), progress=False)
    dask_time = time.perf_counter() - start
    print(format_summary_table(summarize_cells(on_dask.records)))
    print(f"\n{len(on_dask.records)} runs on {args.workers} Dask workers in {dask_time:.1f} s")

    serial = run_sweep(drone, sweep, workers=1, progress=False)
    same = ([replace(r, wall_time=0.0) for r in on_dask.records]
            == [replace(r, wall_time=0.0) for r in serial.records])
    print("records identical to the serial sweep:", same)
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
