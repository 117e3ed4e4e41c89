"""``stmpc plot``: draw the runs of a results file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from stmpc.cli import argtypes
from stmpc.cli.common import (
    EXIT_OK,
    subparser,
)
from stmpc.errors import StmpcError


def _add_plot_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "plot", "draw the runs of a results file (like the paper's Fig. 1)",
        "Draw the first state of each run against time over the task's named regions\n"
        "(coloured boxes over their time windows), with the trigger instants as dots.",
        "examples:\n"
        "  stmpc run scenarios/drone.toml --runs 2 --out runs.json\n"
        "  stmpc plot runs.json --out fig.png\n"
        "  stmpc plot runs.json --out fig.png --runs 0 3 --title 'K = 0.001'",
    )
    parser.add_argument("results", type=Path, metavar="FILE.json",
                        help="results file written by stmpc run --out")
    parser.add_argument("--out", type=Path, required=True, metavar="FIG.png",
                        help="figure file to write (format from the extension)")
    parser.add_argument("--runs", type=argtypes.nonnegative_int, nargs="+", default=None,
                        metavar="R",
                        help="indices of the runs to draw (default: the first 5)")
    parser.add_argument("--title", default=None, help="figure title")
    parser.set_defaults(handler=_cmd_plot)


def _cmd_plot(args: argparse.Namespace) -> int:
    from stmpc.io.scenario_file import scenario_from_dict
    from stmpc.plotting import plot_trajectories

    try:
        document = json.loads(args.results.read_text())
        source = document["scenario"]["source"]
        runs = document["runs"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StmpcError(f"{args.results}: not a results file of stmpc run ({exc})") from exc
    scenario = scenario_from_dict(source, str(args.results))
    picks = args.runs if args.runs is not None else list(range(min(5, len(runs))))
    bad = [r for r in picks if r >= len(runs)]
    if bad:
        raise StmpcError(f"--runs {bad}: the file holds {len(runs)} runs (0..{len(runs) - 1})")
    c = document.get("controller", {})
    title = args.title or (f"{scenario.name}: K = {c.get('K')}, T_max = {c.get('T_max')}"
                           if c else scenario.name)
    fig = plot_trajectories(scenario, [runs[r] for r in picks], title=title)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    print(f"wrote {args.out} ({len(picks)} runs)")
    return EXIT_OK
