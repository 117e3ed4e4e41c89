"""``stmpc sweep``: closed-loop runs over K × T_max × seeds, parallel and resumable.

The sweep machinery (:mod:`stmpc.experiments`) is imported when the command runs, so that
``stmpc --help`` stays quick."""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from stmpc.cli import argtypes
from stmpc.cli.common import subparser
from stmpc.errors import StmpcError
from stmpc.problem.enums import BACKENDS, DISTURBANCE_MODELS, MODES
from stmpc.problem.scenario import BUDGET_BASES

#: The resume key of a run (see :data:`stmpc.io.results_db.RunKey`).
RunKey = tuple

# --------------------------------------------------------------------------- command line
_THRESHOLDS = argtypes.comma_list(argtypes.nonnegative, "numbers >= 0")
_BUDGETS = argtypes.comma_list(argtypes.nonnegative, "numbers >= 0")
_TRIGGER_BOUNDS = argtypes.comma_list(argtypes.positive_int, "whole numbers >= 1")


def sweep_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The arguments of ``stmpc sweep`` (added to ``parser`` when given)."""
    parser = parser or argparse.ArgumentParser(
        prog="stmpc sweep", description="Closed-loop runs over K x T_max x seeds, resumable.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
               "  stmpc sweep scenarios/drone.toml --K 0.001,0.05,0.3 --T-max 5,10 --runs 20 "
               "--out results/sweep.sqlite\n"
               "  stmpc sweep scenarios/drone.toml --mode periodic --robust-first-step off\n"
               "  stmpc sweep drone --K 0.05,0.3 --runs 20 --dask-local 2\n"
               "  stmpc sweep drone --runs 200 --dask-scheduler tcp://scheduler:8786",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO",
                        help="scenario file, or the name of a packaged scenario (drone)")
    parser.add_argument("--K", type=_THRESHOLDS, default=None,
                        help="thresholds, comma separated (default: controller.K)")
    parser.add_argument("--T-max", type=_TRIGGER_BOUNDS, default=None, dest="T_max",
                        help="largest intervals, comma separated (default: T_max)")
    parser.add_argument("--runs", type=argtypes.nonnegative_int, default=None,
                        help="seeds per cell (default: simulation.runs)")
    parser.add_argument("--seed", type=argtypes.nonnegative_int, default=None,
                        help="seeds SEED, SEED+1, ... (default: simulation.seed)")
    parser.add_argument("--mode", type=argtypes.choice_list(MODES), default=["self_triggered"],
                        help="self_triggered, periodic, open_loop (comma separated; T_max "
                             "does not change periodic and open-loop runs)")
    parser.add_argument("--disturbance", type=argtypes.choice_list(DISTURBANCE_MODELS),
                        default=None,
                        help="uniform, vertex, zero, adversarial (comma separated; default: "
                             "simulation.disturbance)")
    parser.add_argument("--robust-first-step", choices=("on", "off", "both"), default=None,
                        help="the §3.7 constraint (default: controller setting)")
    parser.add_argument("--plan-for-interval", action="store_true",
                        help="longer intervals within a cost budget (§3.10)")
    parser.add_argument("--interval-budget", type=_BUDGETS, default=None, metavar="EPS",
                        help="cost ≤ (1+EPS)·J*, comma separated (default: scenario)")
    parser.add_argument("--budget-basis", choices=BUDGET_BASES, default=None, metavar="B",
                        dest="interval_budget_basis",
                        help="run (default: spent cost + J*) or plan (J* alone)")
    parser.add_argument("--out", type=Path, default=None, metavar="RESULTS",
                        help="results database, e.g. results/sweep.sqlite (resumed when "
                             "present; .sqlite added when there is no suffix)")
    parser.add_argument("--backend", choices=BACKENDS, default="python",
                        help="set backend for beliefs and checks (default python)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes (default: all cores; 1 = this process)")
    dask = parser.add_mutually_exclusive_group()
    dask.add_argument("--dask-scheduler", default=None, metavar="ADDRESS",
                      help="run on the Dask cluster whose scheduler is at ADDRESS "
                           "(tcp://host:8786); --workers is then ignored")
    dask.add_argument("--dask-local", type=argtypes.positive_int, default=None, metavar="N",
                      help="run on a Dask LocalCluster of N worker processes started for "
                           "this sweep")
    parser.add_argument("--cache-dir", type=Path, default=None,
                        help="feasible-set cache (default: $STMPC_CACHE_DIR or ~/.cache/stmpc)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bar (default: when stderr is a terminal)")
    parser.add_argument("--json", action="store_true", help="print the per-cell summary as JSON")
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, taken like Ctrl-C by ``stmpc sweep`` (same clean stop, exit code 143)."""

    signum = signal.SIGTERM


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _kept_runs(out: Path | None, keys: set[RunKey]) -> int:
    """How many runs of ``keys`` the results files at ``out`` hold (quietly)."""
    if out is None or not keys:
        return 0
    from stmpc.io.results_db import ResultsStore

    try:
        return sum(key in keys for key in ResultsStore(out).records())
    except (StmpcError, OSError):
        return 0


def sweep_main(argv: Sequence[str] | None = None, *,
               args: argparse.Namespace | None = None) -> int:
    """``stmpc sweep``: run the sweep, print the per-cell summary; exit code 0, 1 when some
    run failed (its traceback on stderr), 130 on Ctrl-C and 143 on SIGTERM (the finished runs
    are kept; one line on stderr says how many)."""
    if args is None:
        args = sweep_parser().parse_args(argv)
    keys: set[RunKey] = set()
    try:
        with _sigterm_as_interrupt():
            return _sweep_command(args, keys)
    except KeyboardInterrupt as exc:
        signum = int(getattr(exc, "signum", signal.SIGINT))
        if args.out is None:
            print("interrupted; no results path (--out) was given, so no runs were kept",
                  file=sys.stderr)
        else:
            print(f"interrupted; {_kept_runs(args.out, keys)} runs kept, resume with the same "
                  "command", file=sys.stderr)
        return 128 + signum


def _sweep_command(args: argparse.Namespace, keys: set[RunKey]) -> int:
    """The body of :func:`sweep_main`; fills ``keys`` with the sweep's run keys first."""
    from stmpc.experiments.grid import Sweep, config_hash, interval_aware_sweep, run_key
    from stmpc.experiments.summary import format_summary_table, summarize_cells
    from stmpc.experiments.sweep import run_sweep
    from stmpc.io.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    c, s = scenario.controller, scenario.simulation
    robust = {"on": (True,), "off": (False,), "both": (True, False),
              None: (c.robust_first_step,)}[args.robust_first_step]
    runs = s.runs if args.runs is None else args.runs
    first = s.seed if args.seed is None else args.seed
    sweep = Sweep.grid(args.K or [c.K], args.T_max or [c.T_max], range(first, first + runs),
                       modes=args.mode, robust_first_step=robust,
                       disturbances=args.disturbance or [s.disturbance])
    if args.plan_for_interval or c.interval_aware:
        sweep = interval_aware_sweep(sweep, args.interval_budget or [c.interval_budget],
                                     args.interval_budget_basis or c.interval_budget_basis)
    chash = config_hash(scenario)
    keys.update(run_key(scenario.name, chash, cell, seed)
                for cell in sweep.cells for seed in sweep.seeds)
    from stmpc.experiments.cluster import dask_executor

    with dask_executor(getattr(args, "dask_scheduler", None),
                       getattr(args, "dask_local", None)) as executor:
        outcome = run_sweep(scenario, sweep, results=args.out, workers=args.workers,
                            executor=executor, progress=args.progress,
                            cache_dir=args.cache_dir, backend=getattr(args, "backend", "python"))
    summary = summarize_cells(outcome.records)
    if args.json:
        print(json.dumps({"summary": summary, "computed": outcome.computed,
                          "resumed": outcome.resumed, "failed": len(outcome.failures),
                          "wall_time": outcome.wall_time, "cpu_time": outcome.cpu_time},
                         indent=2))
    else:
        print(format_summary_table(summary))
        print(f"\n{outcome.computed} runs simulated, {outcome.resumed} resumed, "
              f"{len(outcome.failures)} failed, wall time {outcome.wall_time:.2f} s, "
              f"{outcome.cpu_time:.2f} s CPU in the workers")
    for failure in outcome.failures:
        print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
    return 1 if outcome.failures else 0


def _add_sweep_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "sweep", "closed-loop runs over K x T_max x seeds, parallel and resumable",
        "Simulate every combination of thresholds K, trigger bounds T_max, controller modes,\n"
        "disturbance models and seeds, in parallel over the cores (a concurrent.futures\n"
        "executor; or a Dask cluster: --dask-local N, --dask-scheduler ADDRESS), writing\n"
        "each finished run to an SQLite database (--out) so that an interrupted sweep\n"
        "resumes where it stopped. Prints the per-cell summary; stmpc export writes the\n"
        "database as CSV or JSON lines.",
        "examples:\n"
        "  stmpc sweep scenarios/drone.toml --K 0.001,0.05,0.3 --T-max 5,10 --runs 20 "
        "--out results/sweep\n"
        "  stmpc sweep scenarios/drone.toml --robust-first-step both --disturbance "
        "uniform,vertex\n"
        "  stmpc sweep scenarios/drone.toml --mode periodic,open_loop --runs 20",
    )
    sweep_parser(parser)
    parser.set_defaults(handler=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    return sweep_main(args=args)
