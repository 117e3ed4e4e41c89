"""``stmpc plot``: draw the runs of a results file."""

from __future__ import annotations

import argparse
import json
import sys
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
        "Draw states of each run against time over the task's named regions (coloured\n"
        "boxes over their time windows), with the trigger instants as dots: one panel per\n"
        "state (default the first), and with --inputs one panel per input. Axis labels carry\n"
        "the units of the scenario's [system] units.",
        "examples:\n"
        "  stmpc run scenarios/drone.toml --runs 2 --out runs.json\n"
        "  stmpc plot runs.json --out fig.png\n"
        "  stmpc plot runs.json --out fig.png --run-index 0 3 --title 'K = 0.001'\n"
        "  stmpc plot runs.json --out fig.png --state z,vz --inputs",
    )
    parser.add_argument("results", type=Path, metavar="FILE.json",
                        help="results file written by stmpc run --out")
    parser.add_argument("--out", type=Path, required=True, metavar="FIG.png",
                        help="figure file to write (format from the extension)")
    parser.add_argument("--run-index", type=argtypes.nonnegative_int, nargs="+", default=None,
                        metavar="R",
                        help="indices of the runs to draw (default: the first 5)")
    # the older spelling, which run and sweep use for a number of runs: kept, not shown
    parser.add_argument("--runs", dest="runs_deprecated", type=argtypes.nonnegative_int,
                        nargs="+", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--state", action="append", default=[], metavar="NAME",
                        help="state to draw, one panel each (repeatable or comma separated; "
                             "default: the first state)")
    parser.add_argument("--inputs", action="store_true",
                        help="also draw the applied inputs, one panel per input")
    parser.add_argument("--title", default=None, help="figure title")
    parser.set_defaults(handler=_cmd_plot)


def _cmd_plot(args: argparse.Namespace) -> int:
    from stmpc.io.scenario_file import scenario_from_dict, scenario_units
    from stmpc.plotting import plot_trajectories

    try:
        document = json.loads(args.results.read_text())
        source = document["scenario"]["source"]
        runs = document["runs"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StmpcError(f"{args.results}: not a results file of stmpc run ({exc})") from exc
    scenario = scenario_from_dict(source, str(args.results))
    picks = args.run_index
    if args.runs_deprecated is not None:
        if picks is not None:
            raise StmpcError("give --run-index only (--runs is its deprecated spelling)")
        print("note: plot --runs is deprecated (run and sweep use --runs for a number of runs);"
              " use --run-index", file=sys.stderr)
        picks = args.runs_deprecated
    if picks is None:
        picks = list(range(min(5, len(runs))))
    bad = [r for r in picks if r >= len(runs)]
    if bad:
        raise StmpcError(f"--run-index {bad}: the file holds {len(runs)} runs "
                         f"(0..{len(runs) - 1})")
    c = document.get("controller", {})
    title = args.title or (f"{scenario.name}: K = {c.get('K')}, T_max = {c.get('T_max')}"
                           if c else scenario.name)
    states = [name.strip() for item in args.state for name in item.split(",") if name.strip()]
    unknown = [name for name in states if name not in scenario.state_names]
    if unknown:
        raise StmpcError(f"--state {unknown[0]}: not a state of {scenario.name} (states: "
                         f"{', '.join(scenario.state_names)})")
    fig = plot_trajectories(scenario, [runs[r] for r in picks], title=title,
                            states=list(dict.fromkeys(states)) or None, inputs=args.inputs,
                            units=scenario_units(scenario))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    print(f"wrote {args.out} ({len(picks)} runs)")
    return EXIT_OK
