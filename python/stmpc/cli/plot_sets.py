"""``stmpc plot-sets``: draw the robust feasible sets at an instant, with a run's belief."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from stmpc.cli import argtypes
from stmpc.cli.common import (
    EXIT_OK,
    SCENARIO_HELP,
    subparser,
)
from stmpc.errors import StmpcError


def _add_plot_sets_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "plot-sets", "draw the robust feasible sets at an instant (and a run's "
        "belief)",
        "Draw the members of the robust feasible sets X_t^I (paper Def. 2, DESIGN.md §3.1)\n"
        "at instant t, one panel per remaining set I, projected onto two state coordinates\n"
        "(exact projections of the polytopes). With --run, a run's belief at t (predicted\n"
        "from its last trigger instant before t with the inputs it applied), its trajectory,\n"
        "trigger instants and x_t are drawn over them: while every belief piece lies inside\n"
        "the sets of its panel, the controller may keep applying its plan open loop.",
        "examples:\n"
        "  stmpc plot-sets drone --t 3 --out sets.png\n"
        "  stmpc run drone --runs 1 --out run.json\n"
        "  stmpc plot-sets drone --t 3 --run run.json --out sets_run.png\n"
        "  stmpc plot-sets planar --t 4 --dims px,py --out planar_sets.png",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO", help=SCENARIO_HELP)
    parser.add_argument("--t", type=argtypes.nonnegative_int, required=True,
                        help="instant, 0 <= t <= T")
    parser.add_argument("--dims", default=None, metavar="A,B",
                        help="two state names (or indices from 0) to draw, comma separated "
                             "(default: the first two states)")
    parser.add_argument("--run", type=Path, default=None, metavar="RESULTS.json",
                        help="results file of stmpc run on the same scenario: overlay a run")
    parser.add_argument("--run-index", type=argtypes.nonnegative_int, default=0, metavar="R",
                        help="which run of the file to overlay (default 0)")
    parser.add_argument("--cache-dir", type=Path, default=None, metavar="DIR",
                        help="feasible-set cache folder (default $STMPC_CACHE_DIR or "
                             "~/.cache/stmpc)")
    parser.add_argument("--out", type=Path, required=True, metavar="FIG.png",
                        help="figure file to write (format from the extension)")
    parser.add_argument("--title", default=None, help="figure title")
    parser.set_defaults(handler=_cmd_plot_sets)


def _cmd_plot_sets(args: argparse.Namespace) -> int:
    from stmpc.io.cache import load_or_compute
    from stmpc.io.scenario_file import load_scenario, scenario_units
    from stmpc.plotting.sets import plot_feasible_sets

    scenario = load_scenario(args.scenario)
    names, T = scenario.state_names, scenario.horizon
    if args.t > T:
        raise StmpcError(f"--t {args.t}: need 0 <= t <= T = {T}")
    if len(names) < 2:
        raise StmpcError("plot-sets draws two state coordinates; the scenario has one state")
    dims = (0, 1) if args.dims is None else _state_dims(args.dims, names)
    run = None
    if args.run is not None:
        try:
            document = json.loads(args.run.read_text())
            runs, model = document["runs"], document["scenario"].get("model_hash")
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise StmpcError(f"{args.run}: not a results file of stmpc run ({exc})") from exc
        if model != scenario.model_hash():
            raise StmpcError(f"{args.run}: the runs are of another model than {args.scenario} "
                             "(dynamics, sets, task or horizon differ)")
        if args.run_index >= len(runs):
            raise StmpcError(f"--run-index {args.run_index}: the file holds {len(runs)} runs")
        run = runs[args.run_index]
    sets = load_or_compute(scenario, args.cache_dir)
    fig = plot_feasible_sets(scenario, sets, args.t, dims=dims, run=run,
                             units=scenario_units(scenario), title=args.title)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    count = len(scenario.normal_form.remaining_sets(args.t))
    print(f"wrote {args.out} (t = {args.t}, {count} remaining sets, dims "
          f"{names[dims[0]]}, {names[dims[1]]})")
    return EXIT_OK


def _state_dims(text: str, names: Sequence[str]) -> tuple[int, int]:
    """``--dims a,b``: two different state names or indices."""
    parts = [p.strip() for p in text.split(",")]
    dims = []
    for part in parts:
        if part in names:
            dims.append(list(names).index(part))
        elif part.isdigit() and int(part) < len(names):
            dims.append(int(part))
        else:
            raise StmpcError(f"--dims {text}: {part!r} is not a state (states: "
                             f"{', '.join(names)}, or indices 0..{len(names) - 1})")
    if len(dims) != 2 or dims[0] == dims[1]:
        raise StmpcError(f"--dims {text}: give two different states")
    return dims[0], dims[1]
