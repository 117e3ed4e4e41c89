"""``stmpc check``: validate a scenario file and summarise it."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from stmpc.cli.common import (
    EXIT_OK,
    SCENARIO_HELP,
    cost_text,
    set_text,
    subparser,
    vector_text,
)
from stmpc.problem.enums import BACKENDS


def _add_check_parser(subparsers: Any) -> None:
    parser = subparser(
        subparsers, "check", "validate a scenario file and summarise it",
        "Validate a scenario file (every key, shape, set and the task) and print a summary:\n"
        "states, inputs, sets, the task's normal form with the window of every sub-task, and\n"
        "how many remaining sets (paper Def. 1) occur over the horizon.",
        "examples:\n  stmpc check scenarios/drone.toml\n  stmpc check scenarios/planar.toml\n"
        "  stmpc check scenarios/drone.toml --backend julia   # is the Julia backend usable?",
    )
    parser.add_argument("scenario", type=Path, metavar="SCENARIO", help=SCENARIO_HELP)
    parser.add_argument("--backend", choices=BACKENDS, default=None,
                        help="also create this set backend for the scenario and report whether "
                             "it works (fails fast with instructions when Julia is missing)")
    parser.set_defaults(handler=_cmd_check)


def _cmd_check(args: argparse.Namespace) -> int:
    from stmpc.io.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    print(format_summary(scenario, str(args.scenario)))
    if args.backend is not None:
        from stmpc.reach.backends import make_backend

        system = scenario.system
        backend = make_backend(args.backend, system.A, system.B, scenario.W)
        print(f"backend    {backend.name}: ready")
    return EXIT_OK


def format_summary(scenario: Any, source: str = "") -> str:
    """A human summary of a :class:`~stmpc.problem.scenario.Scenario` (``stmpc check``)."""
    from stmpc.spec.printing import format_state_formula

    system, form = scenario.system, scenario.normal_form
    lines = [f"scenario   {scenario.name}" + (f"  ({source})" if source else "")]
    description = scenario.source.get("description") if scenario.source else None
    if description:
        lines.append(f"           {description}")
    lines += [
        f"states     {', '.join(system.state_names)}  (n = {system.n})",
        f"inputs     {', '.join(system.input_names)}  (m = {system.m})",
        f"x0         {vector_text(scenario.x0)}",
        f"X          {set_text(scenario.X, system.state_names)}",
        f"U          {set_text(scenario.U, system.input_names)}",
        f"W          {set_text(scenario.W, system.state_names)}",
        f"horizon    T = {scenario.horizon}",
        f"task       {scenario.task.text or scenario.task}",
        f"cost       {cost_text(scenario.cost)}",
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
