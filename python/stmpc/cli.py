"""The ``stmpc`` command line (``stmpc …`` or ``python -m stmpc …``).

Sub-commands:

* ``stmpc check SCENARIO.toml`` — validate a scenario file and summarise it (states, sets,
  the task's normal form with the windows of its sub-tasks, remaining sets, settings).
* ``stmpc plan SCENARIO.toml`` — solve Problem 1 (paper §III, DESIGN.md §2) once, at instant
  ``t`` from the scenario's ``x0``, and print cost, robustness, solve time, status and inputs.

Each sub-command is one ``_add_<name>_parser(subparsers)`` + ``_cmd_<name>(args) -> int`` pair,
registered in :data:`_COMMANDS`. Exit codes: 0 success, 1 an infeasible Problem 1, 2 a usage
error or any :class:`~stmpc.errors.StmpcError` (message on stderr, no traceback).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from stmpc import __version__, argtypes
from stmpc.errors import StmpcError
from stmpc.geometry.polytope import HPolytope

EXIT_OK = 0
EXIT_INFEASIBLE = 1
EXIT_ERROR = 2

_DESCRIPTION = """\
Self-triggered model predictive control under signal temporal logic (STL) tasks.

A scenario file (TOML) describes the linear system x+ = A x + B u + w, the sets X, U, W, the
task, the cost and the controller settings; see README.md for the format."""

_EPILOG = """\
examples:
  stmpc check scenarios/drone.toml
  stmpc plan scenarios/drone.toml --K 0.3 --json
  stmpc run scenarios/drone.toml --K 0.05 --runs 20 --out results/drone.json
  stmpc plot results/drone.json --out results/drone.png
  stmpc sweep scenarios/drone.toml --K 0.001,0.05,0.3 --T-max 5,10 --out results/sweep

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


def _subparser(subparsers: Any, name: str, summary: str, description: str, epilog: str
               ) -> argparse.ArgumentParser:
    return subparsers.add_parser(
        name, help=summary, description=description, epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


# --------------------------------------------------------------------------- check
def _add_check_parser(subparsers: Any) -> None:
    parser = _subparser(
        subparsers, "check", "validate a scenario file and summarise it",
        "Validate a scenario file (every key, shape, set and the task) and print a summary:\n"
        "states, inputs, sets, the task's normal form with the window of every sub-task, and\n"
        "how many remaining sets (paper Def. 1) occur over the horizon.",
        "examples:\n  stmpc check scenarios/drone.toml\n  stmpc check scenarios/planar.toml\n"
        "  stmpc check scenarios/drone.toml --backend julia   # is the Julia backend usable?",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO.toml", help="scenario file")
    parser.add_argument("--backend", choices=("python", "julia"), default=None,
                        help="also create this set backend for the scenario and report whether "
                             "it works (fails fast with instructions when Julia is missing)")
    parser.set_defaults(handler=_cmd_check)


def _cmd_check(args: argparse.Namespace) -> int:
    from stmpc.experiments.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    print(format_summary(scenario, str(args.scenario)))
    if args.backend is not None:
        from stmpc.reach.backends import make_backend

        system = scenario.system
        backend = make_backend(args.backend, system.A, system.B, scenario.W)
        print(f"backend    {backend.name}: ready")
    return EXIT_OK


def format_summary(scenario: Any, source: str = "") -> str:
    """A human summary of a :class:`~stmpc.experiments.scenario.Scenario` (``stmpc check``)."""
    from stmpc.spec.printing import format_state_formula

    system, form = scenario.system, scenario.normal_form
    lines = [f"scenario   {scenario.name}" + (f"  ({source})" if source else "")]
    description = scenario.source.get("description") if scenario.source else None
    if description:
        lines.append(f"           {description}")
    lines += [
        f"states     {', '.join(system.state_names)}  (n = {system.n})",
        f"inputs     {', '.join(system.input_names)}  (m = {system.m})",
        f"x0         {_vector_text(scenario.x0)}",
        f"X          {_set_text(scenario.X, system.state_names)}",
        f"U          {_set_text(scenario.U, system.input_names)}",
        f"W          {_set_text(scenario.W, system.state_names)}",
        f"horizon    T = {scenario.horizon}",
        f"task       {scenario.task.text or scenario.task}",
        f"cost       {_cost_text(scenario.cost)}",
        f"normal form: {len(form.subtasks)} sub-tasks",
    ]
    names = system.state_names
    for i, sub in enumerate(form.subtasks):
        window = f"[{sub.a}, {sub.b}]"
        if sub.kind == "G":
            body = f"G  {window:<9} {format_state_formula(sub.keep, names)}"
        else:
            keep = format_state_formula(sub.keep, names)
            reach = format_state_formula(sub.reach, names)
            body = f"U' {window:<9} ({keep}) U' ({reach})"
        lines.append(f"  {i}  {body}   [task part {sub.source}]")
    counts = [len(form.remaining_sets(t)) for t in range(scenario.horizon + 1)]
    lines.append(
        f"remaining sets: {sum(counts)} over t = 0..{scenario.horizon} "
        f"(at most {max(counts)} at one instant)"
    )
    c, s = scenario.controller, scenario.simulation
    lines.append(
        f"controller K = {c.K:g}, T_max = {c.T_max}, robust first step "
        f"{'on' if c.robust_first_step else 'off'}, solver {c.solver}, "
        f"time limit {c.time_limit:g} s, gap {c.gap:g}"
    )
    lines.append(f"simulation {s.runs} runs, {s.disturbance} disturbances, seed {s.seed}")
    if scenario.regions:
        lines.append("regions    " + "; ".join(f"{k} = {v}" for k, v in scenario.regions.items()))
    return "\n".join(lines)


# --------------------------------------------------------------------------- plan
def _add_plan_parser(subparsers: Any) -> None:
    parser = _subparser(
        subparsers, "plan", "solve Problem 1 once and print the plan",
        "Solve Problem 1 (minimum cost subject to robustness >= K of the remaining task,\n"
        "u in U, x in X) at instant t from the scenario's x0. The pending sub-tasks are all\n"
        "those whose window has not ended before t. Prints cost, robustness, solve time,\n"
        "status and the planned inputs with the nominal states.",
        "examples:\n"
        "  stmpc plan scenarios/drone.toml\n"
        "  stmpc plan scenarios/drone.toml --K 0.3 --solver scip\n"
        "  stmpc plan scenarios/planar.toml --json > plan.json\n"
        "  stmpc plan scenarios/drone.toml --write-model problem1.mps\n\n"
        "exit codes: 0 solved, 1 infeasible (the largest reachable robustness is printed),\n"
        "2 usage or scenario error",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO.toml", help="scenario file")
    parser.add_argument("--K", type=argtypes.nonnegative, default=None,
                        help="robustness threshold (default: controller.K of the scenario)")
    parser.add_argument("--t", type=argtypes.nonnegative_int, default=0,
                        help="instant to plan at, 0 <= t < T (default 0)")
    parser.add_argument("--solver", choices=("auto", "bnb", "scip"), default=None,
                        help="auto (default from the scenario), bnb (structured branch and "
                             "bound, quadratic or L1 costs) or scip (mixed-integer program)")
    parser.add_argument("--time-limit", type=argtypes.positive, default=None, metavar="S",
                        help="solver time limit in seconds (default: controller.time_limit)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--write-model", type=Path, default=None, metavar="FILE",
                        help="also write Problem 1 as the big-M MIQP/MILP SCIP solves, to "
                             "FILE.lp, FILE.mps or FILE.cip (for any other solver)")
    parser.set_defaults(handler=_cmd_plan)


def _cmd_plan(args: argparse.Namespace) -> int:
    from stmpc.experiments.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    from stmpc.planning import PlannerSettings, plan

    t = args.t
    if t >= scenario.horizon:
        raise StmpcError(
            f"--t {t} is not an instant to plan at: need 0 <= t < T = {scenario.horizon}"
        )
    K = scenario.controller.K if args.K is None else args.K
    form = scenario.normal_form
    indices = form.all_indices - form.before(t)
    settings = PlannerSettings(
        solver=args.solver or scenario.controller.solver,
        time_limit=scenario.controller.time_limit if args.time_limit is None else args.time_limit,
        gap=scenario.controller.gap,
    )
    if args.write_model is not None:
        _write_model(scenario, t, indices, K, args.write_model)
    result = plan(scenario, t, scenario.x0, indices, K, settings=settings)
    if args.json:
        print(json.dumps(plan_record(scenario, result, t, K, indices), indent=2))
    else:
        print(format_plan(scenario, result, t, K, indices, str(args.scenario)))
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE


def _write_model(scenario: Any, t: int, indices: frozenset[int], K: float, path: Path) -> None:
    """``stmpc plan --write-model``: the model of Problem 1 at ``(t, x0, I, K)`` to ``path``."""
    from stmpc.planning import planner_for
    from stmpc.planning.instance import instantiate
    from stmpc.planning.scip_adapter import write_model

    inst = instantiate(planner_for(scenario).rows(t, indices), scenario.x0, K)
    try:
        write_model(inst, scenario.cost, path)
    except (ValueError, OSError) as exc:
        raise StmpcError(f"--write-model: {exc}") from None
    print(f"model written to {path}", file=sys.stderr)


def plan_record(scenario: Any, result: Any, t: int, K: float, indices: frozenset[int]
                ) -> dict[str, Any]:
    """A JSON-ready record of one Problem 1 solve (non-finite numbers become ``null``)."""
    return {
        "scenario": scenario.name,
        "t": t,
        "K": K,
        "x": _json_value(scenario.x0),
        "indices": sorted(indices),
        "status": result.status,
        "feasible": bool(result.feasible),
        "cost": _json_value(result.cost),
        "robustness": _json_value(result.robustness),
        "margin_robustness": _json_value(result.margin_robustness),
        "max_robustness": _json_value(result.max_robustness),
        "solve_time": _json_value(result.solve_time),
        "solver": result.solver,
        "nodes": _json_value(result.nodes),
        "gap": _json_value(result.gap),
        "message": result.message,
        "state_names": list(scenario.state_names),
        "input_names": list(scenario.system.input_names),
        "inputs": _json_value(result.inputs),
        "states": _json_value(result.states),
    }


def format_plan(scenario: Any, result: Any, t: int, K: float, indices: frozenset[int],
                source: str = "") -> str:
    """The human report of one Problem 1 solve (``stmpc plan``)."""
    lines = [
        f"scenario    {scenario.name}" + (f"  ({source})" if source else ""),
        f"problem     Problem 1 at t = {t} from x = {_vector_text(scenario.x0)}, K = {K:g}, "
        f"pending sub-tasks {sorted(indices)}",
        f"status      {result.status}" + (f"  ({result.message})" if result.message else ""),
        f"solver      {result.solver}, {result.solve_time * 1e3:.1f} ms, {result.nodes} nodes, "
        f"gap {float(result.gap):.3g}",
    ]
    if not result.feasible:
        lines.append(
            f"infeasible  no input sequence reaches robustness {K:g}; the largest reachable "
            f"robustness is {_number(result.max_robustness)}"
        )
        return "\n".join(lines)
    lines += [
        f"cost        {_number(result.cost)}",
        f"robustness  {_number(result.robustness)} (as constrained, x_t fixed: "
        f"{_number(result.margin_robustness)})",
        "",
        _trajectory_table(scenario, result, t),
    ]
    return "\n".join(lines)


def _trajectory_table(scenario: Any, result: Any, t: int) -> str:
    inputs = np.asarray(result.inputs, dtype=float).reshape(-1, scenario.system.m)
    states = np.asarray(result.states, dtype=float).reshape(-1, scenario.system.n)
    header = ["t", *scenario.system.input_names, *scenario.state_names]
    rows = []
    for k in range(states.shape[0]):
        u = [f"{v:.4f}" for v in inputs[k]] if k < inputs.shape[0] else ["-"] * inputs.shape[1]
        rows.append([str(t + k), *u, *(f"{v:.4f}" for v in states[k])])
    widths = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(header)]
    out = ["  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True))]
    out += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)


# --------------------------------------------------------------------------- run
def _add_run_parser(subparsers: Any) -> None:
    parser = _subparser(
        subparsers, "run", "simulate closed-loop runs of the self-triggered controller",
        "Simulate N closed-loop runs of Algorithm 1 (self-triggered MPC) on the scenario with\n"
        "seeded disturbances, print a summary (mean trigger interval, samples per run, mean\n"
        "cost, satisfaction rate, events) and optionally write every run to a JSON file.\n"
        "The robust feasible sets are computed once per scenario and cached on disk\n"
        "($STMPC_CACHE_DIR, default ~/.cache/stmpc).",
        "examples:\n"
        "  stmpc run scenarios/drone.toml\n"
        "  stmpc run scenarios/drone.toml --K 0.05 --tmax 10 --runs 200 --disturbance vertex\n"
        "  stmpc run scenarios/drone.toml --paper --out results/drone_paper.json\n"
        "  stmpc run scenarios/drone.toml --periodic --runs 20\n\n"
        "exit codes: 0 every run satisfied the task, 1 some run did not, 2 usage or scenario\n"
        "error",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO.toml", help="scenario file")
    parser.add_argument("--K", type=argtypes.nonnegative, default=None,
                        help="robustness threshold (default: controller.K of the scenario)")
    parser.add_argument("--tmax", type=argtypes.positive_int, default=None, metavar="T_MAX",
                        help="largest trigger interval (default: controller.T_max)")
    parser.add_argument("--runs", type=argtypes.positive_int, default=None, metavar="N",
                        help="number of runs (default: simulation.runs)")
    parser.add_argument("--seed", type=argtypes.nonnegative_int, default=None, metavar="S",
                        help="seed of the first run; run r uses S + r (default: simulation.seed)")
    parser.add_argument("--disturbance", choices=("uniform", "vertex", "zero"), default=None,
                        help="disturbance model (default: simulation.disturbance)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--periodic", action="store_true",
                      help="baseline: observe and re-solve at every instant")
    mode.add_argument("--open-loop", action="store_true",
                      help="baseline: solve once at t = 0 and never observe again")
    parser.add_argument("--paper", action="store_true",
                        help="the paper's controller exactly: no robust first step "
                             "(DESIGN.md §3.7)")
    parser.add_argument("--solver", choices=("auto", "bnb", "scip"), default=None,
                        help="Problem 1 solver (default: controller.solver)")
    parser.add_argument("--backend", choices=("python", "julia"), default="python",
                        help="set backend for beliefs and checks (default python)")
    off = parser.add_argument_group("off-model plant (DESIGN.md §3.4: the controller must "
                                    "detect it and recover)")
    off.add_argument("--disturbance-scale", type=argtypes.nonnegative, default=1.0,
                     metavar="S",
                     help="multiply every disturbance by S (S > 1 leaves W; default 1)")
    off.add_argument("--bias", type=argtypes.finite_vector, default=None, metavar="B1,B2,...",
                     help="constant vector added to every disturbance (one entry per state)")
    off.add_argument("--drop-measurement", type=argtypes.nonnegative_int, action="append",
                     default=[], metavar="T",
                     help="the measurement of a trigger at instant T is lost (repeatable)")
    parser.add_argument("--cache-dir", type=Path, default=None, metavar="DIR",
                        help="feasible-set cache folder (default $STMPC_CACHE_DIR or "
                             "~/.cache/stmpc)")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE.json",
                        help="write the runs and the summary to this JSON file")
    parser.add_argument("--progress", choices=("auto", "on", "off"), default="auto",
                        help="progress bar on stderr (auto: only on a terminal)")
    parser.set_defaults(handler=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
    from stmpc.control.results import summarize
    from stmpc.experiments.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    controller_settings = replace(
        scenario.controller,
        K=scenario.controller.K if args.K is None else args.K,
        T_max=scenario.controller.T_max if args.tmax is None else args.tmax,
        robust_first_step=scenario.controller.robust_first_step and not args.paper,
        solver=args.solver or scenario.controller.solver,
    )
    runs = scenario.simulation.runs if args.runs is None else args.runs
    seed = scenario.simulation.seed if args.seed is None else args.seed
    disturbance = args.disturbance or scenario.simulation.disturbance
    mode = "periodic" if args.periodic else "open_loop" if args.open_loop else "self_triggered"
    show = args.progress == "on" or (args.progress == "auto" and sys.stderr.isatty())
    if args.bias is not None and len(args.bias) != scenario.system.n:
        raise StmpcError(f"--bias has {len(args.bias)} entries; the state has "
                         f"{scenario.system.n} ({', '.join(scenario.state_names)})")
    options = {"scale": args.disturbance_scale,
               "bias": tuple(args.bias) if args.bias is not None else None,
               "drop_measurements": tuple(args.drop_measurement)}
    controller = SelfTriggeredController(scenario, controller_settings, backend=args.backend,
                                         cache_dir=args.cache_dir, mode=mode)
    results = []
    from tqdm import tqdm

    with tqdm(total=runs, desc=f"{scenario.name} {mode}", unit="run", disable=not show,
              file=sys.stderr) as bar:
        for r in range(runs):
            results.append(controller.run(RunOptions(disturbance, seed + r, **options)))
            bar.update(1)
    summary = summarize(results)
    document = {
        "scenario": {"name": scenario.name, "file": str(args.scenario),
                     "model_hash": scenario.model_hash(), "source": scenario.source},
        "controller": {"K": controller_settings.K, "T_max": controller_settings.T_max,
                       "robust_first_step": controller_settings.robust_first_step,
                       "mode": mode, "solver": controller_settings.solver,
                       "backend": args.backend},
        "simulation": {"disturbance": disturbance, "runs": runs, "seed": seed,
                       "disturbance_scale": options["scale"], "bias": options["bias"],
                       "drop_measurements": list(options["drop_measurements"])},
        "runs": [r.to_dict() for r in results],
        "summary": summary,
    }
    if args.out is not None:
        from stmpc.reach.feasible_sets import write_atomic

        write_atomic(args.out, json.dumps(_json_value(document), indent=1).encode())
    print(format_run_summary(scenario, document))
    if args.out is not None:
        print(f"wrote       {args.out}")
    return EXIT_OK if summary["satisfaction_rate"] == 1.0 else EXIT_INFEASIBLE


def format_run_summary(scenario: Any, document: dict[str, Any]) -> str:
    """The human summary of ``stmpc run``."""
    c, sim, summary = document["controller"], document["simulation"], document["summary"]
    events = ", ".join(f"{k}: {v}" for k, v in summary["events"].items()) or "none"
    first_step = "robust first step" if c["robust_first_step"] else "paper (no robust step)"
    return "\n".join([
        f"scenario    {scenario.name}: {c['mode']}, {first_step}, K = {c['K']:g}, "
        f"T_max = {c['T_max']}",
        f"runs        {sim['runs']} ({sim['disturbance']} disturbances, seeds {sim['seed']}.."
        f"{sim['seed'] + sim['runs'] - 1})",
        f"interval    mean trigger interval {summary['mean_trigger_interval']:.3f}",
        f"samples     {summary['samples_per_run']:.2f} per run (periodic MPC: "
        f"{scenario.horizon})",
        f"cost        mean {summary['mean_cost']:.6f} (std {summary['std_cost']:.6f})",
        f"satisfied   {summary['satisfaction_rate'] * 100:.1f}% (min robustness "
        f"{summary['min_robustness']:.4f})",
        f"events      {events}",
    ])


# --------------------------------------------------------------------------- plot
def _add_plot_parser(subparsers: Any) -> None:
    parser = _subparser(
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
    from stmpc.experiments.scenario_file import scenario_from_dict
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


# --------------------------------------------------------------------------- sweep
def _add_sweep_parser(subparsers: Any) -> None:
    from stmpc.experiments.sweep import sweep_parser

    parser = _subparser(
        subparsers, "sweep", "closed-loop runs over K x T_max x seeds, parallel and resumable",
        "Simulate every combination of thresholds K, trigger bounds T_max, controller modes,\n"
        "disturbance models and seeds, in parallel over the cores (a concurrent.futures\n"
        "executor), appending each finished run to PREFIX.csv / PREFIX.jsonl so that an\n"
        "interrupted sweep resumes where it stopped. Prints the per-cell summary.",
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
    from stmpc.experiments.sweep import sweep_main

    return sweep_main(args=args)


# --------------------------------------------------------------------------- registry
_COMMANDS: tuple[Callable[[Any], None], ...] = (
    _add_check_parser, _add_plan_parser, _add_run_parser, _add_plot_parser, _add_sweep_parser,
)


# --------------------------------------------------------------------------- helpers
def _set_text(poly: HPolytope, names: Sequence[str]) -> str:
    bounds = _box_bounds(poly)
    if bounds is None:
        return f"polytope with {poly.n_constraints} constraints in R^{poly.dim}"
    lower, upper = bounds
    return "box " + " x ".join(
        f"[{lo:g}, {hi:g}]" for lo, hi in zip(lower, upper, strict=True)
    ) + f"  ({', '.join(names)})"


def _box_bounds(poly: HPolytope) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` when ``poly`` has exactly the rows of :meth:`HPolytope.box`."""
    n = poly.dim
    if poly.A.shape != (2 * n, n) or not np.array_equal(poly.A, np.vstack([np.eye(n), -np.eye(n)])):
        return None
    return -poly.b[n:], poly.b[:n]


def _cost_text(cost: Any) -> str:
    if cost.kind == "quadratic":
        return "quadratic, sum_k u_k' R u_k" + (" (R = I)" if cost.R is None else
                                                f" (R = {np.asarray(cost.R).tolist()})")
    return "l1, sum_k r . |u_k|" + ("" if cost.weights is None else
                                    f" (r = {np.asarray(cost.weights).tolist()})")


def _vector_text(v: Any) -> str:
    return "[" + ", ".join(f"{x:g}" for x in np.asarray(v, dtype=float).reshape(-1)) + "]"


def _number(value: Any) -> str:
    if value is None:
        return "-"
    value = float(value)
    return f"{value:.6f}" if math.isfinite(value) else str(value)


def _json_value(value: Any) -> Any:
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return [_json_value(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_json_value(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
