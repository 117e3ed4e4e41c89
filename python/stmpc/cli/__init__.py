"""The ``stmpc`` command line (``stmpc …`` or ``python -m stmpc …``): one module per
sub-command, the entry point in :mod:`stmpc.cli.main`."""

from stmpc.cli.common import EXIT_ERROR, EXIT_INFEASIBLE, EXIT_OK
from stmpc.cli.main import build_parser, main

__all__ = ["EXIT_ERROR", "EXIT_INFEASIBLE", "EXIT_OK", "build_parser", "main"]
