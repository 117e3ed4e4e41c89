"""``stmpc run``: closed-loop runs of a controller on the model, summarised."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from stmpc.cli import argtypes
from stmpc.cli.common import (
    EXIT_INFEASIBLE,
    EXIT_OK,
    SCENARIO_HELP,
    json_value,
    subparser,
)
from stmpc.errors import StmpcError
from stmpc.problem.enums import BACKENDS, DISTURBANCE_MODELS, MODES, SOLVERS
from stmpc.problem.scenario import BUDGET_BASES


def _add_run_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "run", "simulate closed-loop runs of the self-triggered controller",
        "Simulate N closed-loop runs (Algorithm 1, or a baseline with --mode) with seeded\n"
        "disturbances and print a summary; --out writes every run to JSON. The robust\n"
        "feasible sets are cached ($STMPC_CACHE_DIR, default ~/.cache/stmpc).",
        "examples:\n"
        "  stmpc run scenarios/drone.toml --K 0.05 --T-max 10 --runs 200 --disturbance vertex\n"
        "  stmpc run scenarios/drone.toml --mode periodic --json\n"
        "exit codes: 0 every run satisfied the task, 1 some run did not, 2 usage error",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO", help=SCENARIO_HELP)
    parser.add_argument("--K", type=argtypes.nonnegative, default=None,
                        help="robustness threshold (default: controller.K)")
    parser.add_argument("--T-max", type=argtypes.positive_int, default=None, dest="T_max",
                        metavar="T_MAX",
                        help="largest trigger interval (default: controller.T_max)")
    parser.add_argument("--runs", type=argtypes.positive_int, default=None, metavar="N",
                        help="number of runs (default: simulation.runs)")
    parser.add_argument("--seed", type=argtypes.nonnegative_int, default=None, metavar="S",
                        help="seeds S, S+1, ... (default: simulation.seed)")
    parser.add_argument("--disturbance", choices=DISTURBANCE_MODELS, default=None,
                        help="disturbance model (adversarial: the worst vertex of W at each "
                             "step)")
    parser.add_argument("--mode", choices=MODES, default="self_triggered",
                        help="self_triggered (default), or a baseline: periodic (observe and "
                             "re-solve every instant), open_loop (solve once at t = 0)")
    parser.add_argument("--paper", action="store_true",
                        help="the paper's controller: no robust first step (§3.7)")
    parser.add_argument("--plan-for-interval", action="store_true",
                        help="longer intervals within a cost budget (§3.10)")
    parser.add_argument("--interval-budget", type=argtypes.nonnegative, default=None,
                        metavar="EPS", help="cost ≤ (1+EPS)·J* (default: the scenario's)")
    parser.add_argument("--budget-basis", choices=BUDGET_BASES, default=None, metavar="B",
                        dest="interval_budget_basis",
                        help="run (default: spent cost + J*) or plan (J* alone)")
    parser.add_argument("--solver", choices=SOLVERS, default=None,
                        help="Problem 1 solver (default: controller.solver)")
    parser.add_argument("--backend", choices=BACKENDS, default="python",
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
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bar (default: when stderr is a terminal)")
    parser.add_argument("--json", action="store_true",
                        help="print the settings and summary as JSON (runs: --out)")
    parser.set_defaults(handler=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from stmpc.control.closed_loop import RunOptions, controller_for_mode
    from stmpc.control.results import summarize
    from stmpc.io.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    controller_settings = replace(
        scenario.controller,
        K=scenario.controller.K if args.K is None else args.K,
        T_max=scenario.controller.T_max if args.T_max is None else args.T_max,
        robust_first_step=scenario.controller.robust_first_step and not args.paper,
        solver=args.solver or scenario.controller.solver,
        interval_aware=scenario.controller.interval_aware or args.plan_for_interval,
        interval_budget=(scenario.controller.interval_budget if args.interval_budget is None
                         else args.interval_budget),
        interval_budget_basis=(args.interval_budget_basis
                               or scenario.controller.interval_budget_basis),
    )
    runs = scenario.simulation.runs if args.runs is None else args.runs
    seed = scenario.simulation.seed if args.seed is None else args.seed
    disturbance = args.disturbance or scenario.simulation.disturbance
    mode = args.mode
    show = sys.stderr.isatty() if args.progress is None else args.progress
    if args.bias is not None and len(args.bias) != scenario.system.n:
        raise StmpcError(f"--bias has {len(args.bias)} entries; the state has "
                         f"{scenario.system.n} ({', '.join(scenario.state_names)})")
    options = {"scale": args.disturbance_scale,
               "bias": tuple(args.bias) if args.bias is not None else None,
               "drop_measurements": tuple(args.drop_measurement)}
    controller = controller_for_mode(mode, scenario, controller_settings, backend=args.backend,
                                     cache_dir=args.cache_dir)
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
                       "interval_aware": controller_settings.interval_aware,
                       "interval_budget": controller_settings.interval_budget,
                       "interval_budget_basis": controller_settings.interval_budget_basis,
                       "mode": mode, "solver": controller_settings.solver,
                       "backend": args.backend},
        "simulation": {"disturbance": disturbance, "runs": runs, "seed": seed,
                       "disturbance_scale": options["scale"], "bias": options["bias"],
                       "drop_measurements": list(options["drop_measurements"])},
        "runs": [r.to_dict() for r in results],
        "summary": summary,
    }
    if args.out is not None:
        from stmpc.io.atomic import write_atomic

        write_atomic(args.out, json.dumps(json_value(document), indent=1).encode())
    if args.json:
        brief = {k: v for k, v in document.items() if k != "runs"}
        brief["scenario"] = {k: v for k, v in brief["scenario"].items() if k != "source"}
        print(json.dumps(json_value(brief), indent=2))
    else:
        print(format_run_summary(scenario, document))
        if args.out is not None:
            print(f"wrote       {args.out}")
    return EXIT_OK if summary["satisfaction_rate"] == 1.0 else EXIT_INFEASIBLE


def format_run_summary(scenario: Any, document: dict[str, Any]) -> str:
    """The human summary of ``stmpc run``."""
    c, sim, summary = document["controller"], document["simulation"], document["summary"]
    events = ", ".join(f"{k}: {v}" for k, v in summary["events"].items()) or "none"
    first_step = "robust first step" if c["robust_first_step"] else "paper (no robust step)"
    if c.get("interval_aware") and c["robust_first_step"] and c["mode"] == "self_triggered":
        basis = "" if c["interval_budget_basis"] == "plan" else ", of the run"
        first_step += f", plan for the interval (budget {c['interval_budget']:g}{basis})"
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
