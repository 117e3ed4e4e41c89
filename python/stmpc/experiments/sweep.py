"""Sweeps of closed-loop runs over K × T_max × seeds (× mode × disturbance × robust first step).

A :class:`Sweep` is a list of :class:`Cell` s (one set of controller settings each) and a list of
seeds; :func:`run_sweep` simulates every ``(cell, seed)`` with
:class:`~stmpc.control.closed_loop.SelfTriggeredController` and returns one
:class:`~stmpc.io.results_db.RunRecord` per run, sorted by key.

**Parallelism.** Runs go to a :class:`concurrent.futures.Executor` passed in (default a
``ProcessPoolExecutor`` with ``os.cpu_count()`` workers; ``workers=1`` runs in this process).
Work is shipped in chunks of a few seeds of one cell, together with the scenario and the robust
feasible sets (computed or loaded from the disk cache once, here); each worker process builds
one controller per cell and reuses it for every seed of the cell it receives, so no worker
recomputes the sets. Any executor whose ``submit`` returns :class:`concurrent.futures.Future`
objects can be plugged in without code changes, e.g. a Dask cluster::

    from dask.distributed import Client
    client = Client("tcp://scheduler:8786")          # or Client(LocalCluster(...))
    run_sweep(scenario, sweep, results="results/big.sqlite", executor=client.get_executor())

Ray works through a three-line adapter (``ObjectRef.future()`` is a
``concurrent.futures.Future``)::

    class RayExecutor(concurrent.futures.Executor):
        def submit(self, fn, /, *args, **kwargs):
            return ray.remote(fn).remote(*args, **kwargs).future()

The workers need ``stmpc`` importable; the executor passed in is not shut down. From the command
line, ``stmpc sweep --dask-scheduler ADDRESS`` and ``--dask-local N`` do the same
(:mod:`stmpc.experiments.cluster`, which also shows the Ray adapter in full).

**Resuming.** With ``results=<database>`` (an SQLite file, e.g. ``results/sweep.sqlite``; a
path without suffix gets ``.sqlite``) every finished run is written to the database in a
transaction of its own (:class:`~stmpc.io.results_db.ResultsStore`) and a restarted
sweep skips every run whose key is already there. The key is scenario name,
:func:`~stmpc.experiments.grid.config_hash`, mode, robust first step, disturbance, K, T_max and
seed. One sweep writes a database at a time (a second one is refused); ``stmpc export`` writes
it as CSV or JSON lines.

**Stopping.** A run is kept once its transaction commits, whatever stops the sweep afterwards
(SIGKILL included). On Ctrl-C (``KeyboardInterrupt``) the jobs not started are
cancelled, the ones running get :data:`INTERRUPT_GRACE` seconds to finish and be written, the
remaining workers are killed, and ``KeyboardInterrupt`` is raised again; ``stmpc sweep`` then
prints ``interrupted; N runs kept, resume with the same command`` and exits with 130 (143 on
SIGTERM). The pool's workers ignore SIGINT (the terminal sends it to the whole process group:
only this process handles it) and exit by themselves when this process dies. When a worker
dies (e.g. killed by the OOM killer) the pool is replaced and the unfinished jobs run again,
at most :data:`MAX_POOL_RESTARTS` times a sweep; then, or when an executor passed in fails a
job, its runs become :class:`RunFailure` s (retried by the next resume).

**Determinism.** A run's disturbances come from ``numpy.random.default_rng(seed)`` and its
result depends only on its cell and seed, so the records — every column but ``wall_time`` —
are identical bit for bit whatever the executor, the number of workers or the chunking.
Records are sorted by key before anything is summarised.
"""


from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
import traceback
import warnings
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import (
    BrokenExecutor,
    Executor,
    Future,
    ProcessPoolExecutor,
    as_completed,
    wait,
)
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stmpc.experiments.grid import Cell, Sweep, config_hash, run_key
from stmpc.io.results_db import (
    ResultsStore,
    RunKey,
    RunRecord,
    format_events,
    sort_records,
)
from stmpc.problem.scenario import Scenario

__all__ = ["Cell", "RunFailure", "Sweep", "SweepOutcome", "config_hash", "record_of", "run_key",
           "run_sweep"]


@dataclass(frozen=True)
class RunFailure:
    """A run that raised: its key and the traceback text. It is not written, so a resumed
    sweep tries it again."""

    key: RunKey
    error: str


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` returns.

    ``records``: one per finished run of the sweep, sorted by key (resumed ones included);
    ``runs``: full run dictionaries by key when asked for (``keep_runs=True``);
    ``computed`` / ``resumed``: how many runs were simulated now / found in the results file;
    ``failures``: runs that raised; ``wall_time`` (s) of the whole call; ``cpu_time`` (s)
    the CPU time the simulated runs took, summed over the workers (wherever they ran).
    """

    records: list[RunRecord]
    runs: dict[RunKey, dict] = field(default_factory=dict)
    computed: int = 0
    resumed: int = 0
    failures: list[RunFailure] = field(default_factory=list)
    wall_time: float = 0.0
    cpu_time: float = 0.0


def record_of(scenario_name: str, chash: str, cell: Cell, run: Any) -> RunRecord:
    """The CSV record of a :class:`~stmpc.control.results.RunResult` of ``cell``."""
    return RunRecord(
        scenario=scenario_name, config_hash=chash, mode=cell.key_mode,
        robust_first_step=cell.robust_first_step, K=cell.K, T_max=cell.T_max,
        seed=int(run.seed), disturbance=cell.disturbance, samples=int(run.samples),
        mean_interval=float(run.mean_interval), cost=float(run.cost),
        robustness=float(run.robustness), satisfied=bool(run.satisfied),
        events=format_events(e.kind for e in run.events), wall_time=float(run.wall_time),
    )


# --------------------------------------------------------------------------- worker side
@dataclass(frozen=True)
class _Job:
    scenario: Scenario
    chash: str
    feasible_sets: Any
    cell: Cell
    seeds: tuple[int, ...]
    backend: str
    cache_dir: str | None


#: Controllers of this process, by (config hash, scenario name, cell, backend); bounded LRU.
_CONTROLLERS: OrderedDict[tuple, Any] = OrderedDict()
_MAX_CONTROLLERS = 32


def _controller_for(job: _Job):
    from stmpc.control.closed_loop import SelfTriggeredController

    key = (job.chash, job.scenario.name, job.cell.key_mode, job.cell.robust_first_step,
           job.cell.K, job.cell.T_max, job.backend)
    controller = _CONTROLLERS.get(key)
    if controller is None:
        cell = job.cell
        controller = SelfTriggeredController(
            job.scenario, cell.settings(job.scenario.controller), backend=job.backend,
            feasible_sets=job.feasible_sets if cell.needs_feasible_sets else None,
            cache_dir=job.cache_dir, mode=cell.mode,
        )
        _CONTROLLERS[key] = controller
        while len(_CONTROLLERS) > _MAX_CONTROLLERS:
            _CONTROLLERS.popitem(last=False)
    else:
        _CONTROLLERS.move_to_end(key)
    return controller


def _run_job(job: _Job) -> tuple[list[tuple[RunRecord, dict] | RunFailure], float]:
    """Simulate the seeds of one job (in a worker process); never raises for a failed run.

    Returns the results and the CPU time (s) the job took in its process."""
    start = time.process_time()
    items = _run_seeds(job)
    return items, time.process_time() - start


def _run_seeds(job: _Job) -> list[tuple[RunRecord, dict] | RunFailure]:
    from stmpc.control.closed_loop import RunOptions

    out: list[tuple[RunRecord, dict] | RunFailure] = []
    try:
        controller = _controller_for(job)
    except Exception:  # noqa: BLE001 - reported per run, the sweep goes on
        error = traceback.format_exc()
        return [RunFailure(run_key(job.scenario.name, job.chash, job.cell, s), error)
                for s in job.seeds]
    for seed in job.seeds:
        try:
            run = controller.run(RunOptions(job.cell.disturbance, int(seed)))
            record = record_of(job.scenario.name, job.chash, job.cell, run)
            out.append((record, run.to_dict()))
        except Exception:  # noqa: BLE001
            out.append(RunFailure(run_key(job.scenario.name, job.chash, job.cell, seed),
                                  traceback.format_exc()))
    return out


#: Most seeds in one job: at most this many runs per worker are lost when a sweep is killed.
MAX_CHUNK = 10
#: How many times a sweep replaces its process pool after a worker died.
MAX_POOL_RESTARTS = 2
#: Seconds an interrupted sweep waits for the jobs already running, to keep their runs.
INTERRUPT_GRACE = 2.0
#: Seconds between two checks of a pool worker that its parent process is still alive.
PARENT_CHECK_PERIOD = 0.2


def _init_worker(parent: int) -> None:
    """Initializer of the sweep's pool processes: Ctrl-C is the parent's to handle (ignored
    here), SIGTERM kills (the default), and the process exits once ``parent`` is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="stmpc-parent-watch").start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_PERIOD)
    os._exit(1)  # orphaned: nobody will read this worker's results


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """Hold Ctrl-C while pool processes may be forked (a child forked before its initializer
    ran would print a traceback of its own), then deliver it. No-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        if callable(previous):
            previous(signal.SIGINT, None)
        elif previous != signal.SIG_IGN:
            raise KeyboardInterrupt


class _Pool:
    """The process pool :func:`run_sweep` owns: workers set up by :func:`_init_worker`,
    replaceable after a worker died, killable on interrupt."""

    def __init__(self, workers: int):
        self.workers = workers
        self.restarts = 0
        self.executor = self._new()

    def _new(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.workers, initializer=_init_worker,
                                   initargs=(os.getpid(),))

    def replace(self) -> None:
        self.close(kill=True)
        self.executor = self._new()
        self.restarts += 1

    def close(self, kill: bool = False) -> None:
        """Shut the pool down; with ``kill``, running jobs are killed instead of awaited."""
        if kill:  # ProcessPoolExecutor has no public way to stop a running call before 3.14
            for process in list((getattr(self.executor, "_processes", None) or {}).values()):
                process.kill()
        self.executor.shutdown(wait=True, cancel_futures=True)


Handler = Callable[[list, float], None]


def _execute(jobs: list[_Job], handle: Handler, executor: Executor | None,
             pool: _Pool | None) -> None:
    """Run ``jobs``, calling ``handle(items, cpu)`` here as each one completes: one after the
    other in this process when there is neither ``executor`` nor ``pool``; else all submitted
    at once (module docstring, *Stopping*, for interrupts and lost jobs)."""
    if executor is None and pool is None:
        for job in jobs:
            handle(*_run_job(job))
        return
    remaining = list(jobs)
    while remaining:
        current = pool.executor if pool is not None else executor
        pending: dict[Future, _Job] = {}
        lost: list[tuple[_Job, BaseException]] = []
        try:
            with _sigint_held():
                for job in remaining:
                    try:
                        pending[current.submit(_run_job, job)] = job
                    except Exception as exc:  # noqa: BLE001 - a broken pool refuses new work
                        lost.append((job, exc))
            for future in as_completed(list(pending)):
                job = pending.pop(future)
                try:
                    result = future.result()
                except Exception as exc:  # noqa: BLE001 - the job itself was lost
                    lost.append((job, exc))
                    continue
                handle(*result)
        except BaseException as exc:
            for future in pending:
                future.cancel()
            if isinstance(exc, KeyboardInterrupt) and pool is not None:
                _keep_running(pending, handle)
            raise
        remaining = []
        if not lost:
            break
        if pool is not None and pool.restarts < MAX_POOL_RESTARTS and all(
                isinstance(exc, BrokenExecutor) for _, exc in lost):
            warnings.warn(f"a sweep worker process died ({lost[0][1]}); replacing the pool and "
                          f"running its {len(lost)} unfinished job(s) again", RuntimeWarning,
                          stacklevel=4)
            pool.replace()
            remaining = [job for job, _ in lost]
            continue
        for job, exc in lost:
            error = f"the job of seeds {list(job.seeds)} was lost: {type(exc).__name__}: {exc}"
            handle([RunFailure(run_key(job.scenario.name, job.chash, job.cell, s), error)
                    for s in job.seeds], 0.0)


def _keep_running(pending: Mapping[Future, _Job], handle: Handler) -> None:
    """After an interrupt: give the jobs already running :data:`INTERRUPT_GRACE` s, and hand
    over the results of those that finish (a second interrupt stops the wait)."""
    running = [f for f in pending if not f.cancelled()]
    if not running:
        return
    done, _ = wait(running, timeout=INTERRUPT_GRACE)
    for future in done:
        try:
            result = future.result()
        except Exception:  # noqa: BLE001 - lost with its worker: run again on resume
            continue
        handle(*result)


# --------------------------------------------------------------------------- the sweep
def run_sweep(scenario: Scenario, sweep: Sweep, *, results: str | Path | None = None,
              executor: Executor | None = None, workers: int | None = None,
              progress: bool | None = None, keep_runs: bool = False,
              cache_dir: str | Path | None = None, backend: str = "python",
              chunk_size: int | None = None) -> SweepOutcome:
    """Simulate every run of ``sweep`` on ``scenario`` (module docstring for the details).

    ``results``: the results database (resumable; a path without suffix gets ``.sqlite``);
    ``None`` keeps everything in memory.
    ``executor``: where runs go (not shut down here); default a ``ProcessPoolExecutor`` with
    ``workers`` (default ``os.cpu_count()``) processes, or this process when ``workers == 1``.
    ``progress``: a tqdm bar with ETA on stderr (default: only when stderr is a terminal).
    ``keep_runs``: also return the full run dictionaries (resumed ones read from the
    database).
    ``chunk_size``: seeds per job (default: about eight jobs per worker, at most
    :data:`MAX_CHUNK`; one when running in this process). Results are written as each job
    completes.
    """
    start = time.perf_counter()
    chash = config_hash(scenario)
    keys = {run_key(scenario.name, chash, cell, s): (cell, s)
            for cell in sweep.cells for s in sweep.seeds}
    store = ResultsStore(results) if results is not None else None
    if store is not None:
        store.open()  # the one writer from now on, so what is read next stays true
    try:
        outcome, records, runs = _simulate(scenario, chash, keys, store, executor=executor,
                                           workers=workers, progress=progress,
                                           keep_runs=keep_runs, cache_dir=cache_dir,
                                           backend=backend, chunk_size=chunk_size)
    finally:
        if store is not None:
            store.close()
    outcome.records = sort_records(records.values())
    outcome.runs = runs
    outcome.failures.sort(key=lambda f: f.key)
    outcome.wall_time = time.perf_counter() - start
    if progress or (progress is None and len(keys) > outcome.resumed and sys.stderr.isatty()):
        print(f"sweep: {outcome.computed} runs simulated, {outcome.resumed} resumed, "
              f"{len(outcome.failures)} failed, in {outcome.wall_time:.2f} s "
              f"({outcome.cpu_time:.2f} s CPU in the workers)", file=sys.stderr)
    return outcome


def _simulate(scenario: Scenario, chash: str, keys: Mapping[RunKey, tuple[Cell, int]],
              store: ResultsStore | None, *, executor: Executor | None, workers: int | None,
              progress: bool | None, keep_runs: bool, cache_dir: str | Path | None,
              backend: str, chunk_size: int | None
              ) -> tuple[SweepOutcome, dict[RunKey, RunRecord], dict[RunKey, dict]]:
    """The body of :func:`run_sweep` once its results store is open: resume, then simulate
    the pending runs, writing each as it arrives."""
    done: dict[RunKey, RunRecord] = {}
    if store is not None:
        done = {k: r for k, r in store.records().items() if k in keys}
    runs: dict[RunKey, dict] = store.runs(done) if store is not None and keep_runs else {}
    pending: dict[Cell, list[int]] = {}
    for key, (cell, seed) in keys.items():
        if key not in done:
            pending.setdefault(cell, []).append(seed)
    n_pending = sum(len(v) for v in pending.values())
    outcome = SweepOutcome(records=[], resumed=len(done))
    records = dict(done)
    if n_pending:
        sets = None
        if any(cell.needs_feasible_sets for cell in pending):
            from stmpc.io.cache import load_or_compute

            sets = load_or_compute(scenario, cache_dir)
        n_workers = max(1, int(workers or os.cpu_count() or 1))
        inline = executor is None and n_workers == 1
        pool = _Pool(n_workers) if executor is None and not inline else None
        size = chunk_size or (1 if inline else
                              min(MAX_CHUNK, max(1, math.ceil(n_pending / (8 * n_workers)))))
        jobs = [
            _Job(scenario, chash, sets, cell, tuple(seeds[i:i + size]), backend,
                 None if cache_dir is None else str(cache_dir))
            for cell, seeds in pending.items() for i in range(0, len(seeds), size)
        ]
        bar = _progress_bar(n_pending, len(done), progress)

        def handle(items: list, cpu: float) -> None:
            outcome.cpu_time += cpu
            for item in items:
                if isinstance(item, RunFailure):
                    outcome.failures.append(item)
                    continue
                record, run = item
                if store is not None:
                    store.append(record, run)
                records[record.key] = record
                if keep_runs:
                    runs[record.key] = run
                outcome.computed += 1
            if bar is not None:
                bar.update(len(items))

        finished = False
        try:
            _execute(jobs, handle, executor, pool)
            finished = True
        finally:
            if pool is not None:
                pool.close(kill=not finished)
            if bar is not None:
                bar.close()
    return outcome, records, runs


def _progress_bar(total: int, resumed: int, progress: bool | None):
    show = sys.stderr.isatty() if progress is None else progress
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"runs ({resumed} resumed)" if resumed else "runs",
                unit="run", file=sys.stderr, dynamic_ncols=True)
