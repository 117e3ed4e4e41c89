"""Dask executors for sweeps from the command line (``stmpc sweep --dask-scheduler`` /
``--dask-local``).

:func:`dask_executor` yields a :class:`concurrent.futures.Executor` backed by a Dask
``distributed`` cluster — an existing one by its scheduler address, or a ``LocalCluster`` of
``N`` worker processes (one thread each) started here and shut down afterwards — which
:func:`stmpc.experiments.sweep.run_sweep` uses like its own process pool: the records are the
same bit for bit (sweep module docstring, *Determinism*). The workers need ``stmpc``
importable (installed, or on ``PYTHONPATH`` in their environment).

The Ray equivalent, from Python (``ObjectRef.future()`` is a ``concurrent.futures.Future``)::

    import concurrent.futures, ray
    ray.init(address="auto")                       # or ray.init() for a local one

    class RayExecutor(concurrent.futures.Executor):
        def submit(self, fn, /, *args, **kwargs):
            return ray.remote(fn).remote(*args, **kwargs).future()

    run_sweep(scenario, sweep, results="results/big", executor=RayExecutor())
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from concurrent.futures import Executor

from stmpc.errors import StmpcError

#: Seconds to wait for a scheduler given by address before giving up.
CONNECT_TIMEOUT = 30.0

_INSTALL = "install Dask's distributed scheduler: pip install 'stmpc[dask]'"


@contextlib.contextmanager
def dask_executor(scheduler: str | None = None, local_workers: int | None = None
                  ) -> Iterator[Executor | None]:
    """An executor on the Dask scheduler at ``scheduler`` (``"tcp://host:8786"``), or on a new
    ``LocalCluster`` with ``local_workers`` processes; ``None`` when neither is given.

    Raises :class:`~stmpc.errors.StmpcError` when ``distributed`` is not installed, when both
    are given, or when the scheduler cannot be reached within :data:`CONNECT_TIMEOUT` seconds.
    """
    if scheduler is None and local_workers is None:
        yield None
        return
    if scheduler is not None and local_workers is not None:
        raise StmpcError("give either a Dask scheduler address or a local cluster size, "
                         "not both")
    try:
        import distributed
    except ImportError:
        raise StmpcError(f"a Dask cluster needs the distributed package; {_INSTALL}") from None
    with contextlib.ExitStack() as stack:
        if local_workers is not None:
            if local_workers < 1:
                raise StmpcError(f"a local Dask cluster needs at least 1 worker, got "
                                 f"{local_workers}")
            cluster = stack.enter_context(distributed.LocalCluster(
                n_workers=local_workers, threads_per_worker=1, processes=True,
                dashboard_address=None))
            client = stack.enter_context(distributed.Client(cluster))
        else:
            try:
                client = stack.enter_context(
                    distributed.Client(scheduler, timeout=CONNECT_TIMEOUT))
            except (OSError, TimeoutError, ValueError) as exc:
                raise StmpcError(f"cannot reach the Dask scheduler at {scheduler!r}: "
                                 f"{exc}") from None
        yield client.get_executor()
