"""``stmpc export``: write the runs of a sweep's results database as CSV or JSON lines."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from stmpc.cli.common import EXIT_OK, subparser
from stmpc.errors import StmpcError


def _add_export_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "export", "write the runs of a sweep's results database as CSV or JSON",
        "Write the runs of a results database (stmpc sweep --out) sorted by key: --csv one\n"
        "row per run with the columns scenario .. wall_time; --json one JSON line per run\n"
        "with those columns and \"run\", the run's full record (states, inputs, events, ...).",
        "examples:\n  stmpc export results/sweep.sqlite --csv results/sweep.csv\n"
        "  stmpc export results/sweep.sqlite --json results/sweep.jsonl",
    )
    parser.add_argument("results", type=Path, metavar="RESULTS.sqlite",
                        help="results database written by stmpc sweep --out")
    parser.add_argument("--csv", type=Path, default=None, metavar="FILE", help="CSV to write")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="JSON lines to write")
    parser.set_defaults(handler=_cmd_export)


def _cmd_export(args: argparse.Namespace) -> int:
    from stmpc.io.results_db import export_csv, export_jsonl

    if args.csv is None and args.json is None:
        raise StmpcError("nothing to write: give --csv FILE and/or --json FILE")
    for path, export in ((args.csv, export_csv), (args.json, export_jsonl)):
        if path is not None:
            print(f"wrote {path} ({export(args.results, path)} runs)")
    return EXIT_OK
