"""The ``stmpc`` command line (``stmpc …`` or ``python -m stmpc …``): the entry point.

Sub-commands (one module each in :mod:`stmpc.cli`): ``check`` (validate and summarise a
scenario), ``plan`` (Problem 1 once), ``run`` (closed-loop runs), ``plot`` (draw runs),
``sweep`` (runs over a grid, parallel and resumable). Each module has one
``_add_<name>_parser(subparsers)`` + ``_cmd_<name>(args) -> int`` pair, registered in
:data:`_COMMANDS`. Exit codes: 0 success, 1 an infeasible Problem 1 or a run that missed its
task, 2 a usage error or any :class:`~stmpc.errors.StmpcError` (message on stderr, no
traceback).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

from stmpc import __version__
from stmpc.cli.check import _add_check_parser
from stmpc.cli.common import EXIT_ERROR, EXIT_OK
from stmpc.cli.export import _add_export_parser
from stmpc.cli.plan import _add_plan_parser
from stmpc.cli.plot import _add_plot_parser
from stmpc.cli.plot_sets import _add_plot_sets_parser
from stmpc.cli.run import _add_run_parser
from stmpc.cli.scenarios import _add_scenarios_parser
from stmpc.cli.sweep import _add_sweep_parser
from stmpc.errors import StmpcError

#: The sub-commands, each an ``_add_<name>_parser(subparsers)`` registering its handler.
_COMMANDS: tuple[Callable[[Any], None], ...] = (
    _add_check_parser, _add_plan_parser, _add_run_parser, _add_plot_parser, _add_sweep_parser,
    _add_plot_sets_parser, _add_scenarios_parser, _add_export_parser,
)


_DESCRIPTION = """\
Self-triggered model predictive control under signal temporal logic (STL) tasks.

A scenario file (TOML) describes the linear system x+ = A x + B u + w, the sets X, U, W, the
task, the cost and the controller settings; see README.md for the format."""

_EPILOG = """\
examples:
  stmpc check scenarios/drone.toml
  stmpc plan scenarios/drone.toml --K 0.3 --json
  stmpc run scenarios/drone.toml --K 0.05 --runs 20 --out results/drone.json
  stmpc plot results/drone.json --out results/drone.png --state z,vz --inputs
  stmpc plot-sets drone --t 3 --run results/drone.json --out results/sets.png
  stmpc scenarios
  stmpc sweep scenarios/drone.toml --K 0.001,0.05,0.3 --T-max 5,10 --out results/sweep.sqlite
  stmpc export results/sweep.sqlite --csv results/sweep.csv

'stmpc COMMAND --help' describes each command. Section numbers (DESIGN.md §3.7, ...) refer to
docs/DESIGN.md in the source tree.

exit codes: 0 success, 1 Problem 1 infeasible (plan) or a run that missed its task (run),
2 usage or scenario error"""


# --------------------------------------------------------------------------- entry point
def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_ERROR
    try:
        return args.handler(args)
    except StmpcError as exc:
        print(f"stmpc {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except BrokenPipeError:  # the reader went away (``stmpc check … | head -1``): not an error
        _silence_stdout()
        return EXIT_OK


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush raises nothing."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command of :data:`_COMMANDS` registered."""
    parser = argparse.ArgumentParser(
        prog="stmpc", description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"stmpc {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in _COMMANDS:
        add(subparsers)
    return parser
