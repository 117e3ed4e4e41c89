"""``stmpc scenarios``: list the packaged scenarios (usable by name)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from stmpc.cli.common import (
    EXIT_ERROR,
    EXIT_OK,
    subparser,
)


def _add_scenarios_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "scenarios", "list the packaged scenarios (usable by name)",
        "List the scenarios shipped with stmpc: each can be given by name wherever a\n"
        "scenario file is expected (stmpc check drone, stmpc run drone).",
        "examples:\n  stmpc scenarios\n  stmpc scenarios --paths\n  stmpc run drone --runs 1",
    )
    parser.add_argument("--paths", action="store_true",
                        help="also print the file each name stands for")
    parser.set_defaults(handler=_cmd_scenarios)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from stmpc import scenarios

    listed = scenarios.describe()
    if not listed:
        print("no packaged scenarios found", file=sys.stderr)
        return EXIT_ERROR
    width = max(len(name) for name, _, _ in listed)
    for name, description, file in listed:
        print(f"{name:<{width}}  {description}")
        if args.paths:
            print(f"{'':<{width}}  {file}")
    return EXIT_OK
