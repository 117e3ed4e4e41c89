"""``stmpc plan``: solve Problem 1 once and print the plan."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from stmpc.cli import argtypes
from stmpc.cli.common import (
    EXIT_INFEASIBLE,
    EXIT_OK,
    SCENARIO_HELP,
    json_value,
    number_text,
    subparser,
    vector_text,
)
from stmpc.errors import StmpcError
from stmpc.problem.enums import SOLVERS


def _add_plan_parser(subparsers: Any) -> None:
    parser = subparser(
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
    parser.add_argument("scenario", type=Path, metavar="SCENARIO", help=SCENARIO_HELP)
    parser.add_argument("--K", type=argtypes.nonnegative, default=None,
                        help="robustness threshold (default: controller.K of the scenario)")
    parser.add_argument("--t", type=argtypes.nonnegative_int, default=0,
                        help="instant to plan at, 0 <= t < T (default 0)")
    parser.add_argument("--solver", choices=SOLVERS, default=None,
                        help="auto (default from the scenario), bnb (structured branch and "
                             "bound, quadratic or L1 costs) or scip (mixed-integer program)")
    parser.add_argument("--time-limit", type=argtypes.positive, default=None, metavar="S",
                        help="solver time limit in seconds (default: controller.time_limit)")
    parser.add_argument("--write-model", type=Path, default=None, metavar="FILE",
                        help="also write Problem 1 as the big-M MIQP/MILP SCIP solves, to "
                             "FILE.lp, FILE.mps or FILE.cip (for any other solver)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(handler=_cmd_plan)


def _cmd_plan(args: argparse.Namespace) -> int:
    from stmpc.io.scenario_file import load_scenario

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


def plan_record(scenario: Any, result: Any, t: int, K: float, indices: frozenset[int]
                ) -> dict[str, Any]:
    """A JSON-ready record of one Problem 1 solve (non-finite numbers become ``null``)."""
    return {
        "scenario": scenario.name,
        "t": t,
        "K": K,
        "x": json_value(scenario.x0),
        "indices": sorted(indices),
        "status": result.status,
        "feasible": bool(result.feasible),
        "cost": json_value(result.cost),
        "robustness": json_value(result.robustness),
        "margin_robustness": json_value(result.margin_robustness),
        "max_robustness": json_value(result.max_robustness),
        "solve_time": json_value(result.solve_time),
        "solver": result.solver,
        "nodes": json_value(result.nodes),
        "gap": json_value(result.gap),
        "message": result.message,
        "state_names": list(scenario.state_names),
        "input_names": list(scenario.system.input_names),
        "inputs": json_value(result.inputs),
        "states": json_value(result.states),
    }


def format_plan(scenario: Any, result: Any, t: int, K: float, indices: frozenset[int],
                source: str = "") -> str:
    """The human report of one Problem 1 solve (``stmpc plan``)."""
    lines = [
        f"scenario    {scenario.name}" + (f"  ({source})" if source else ""),
        f"problem     Problem 1 at t = {t} from x = {vector_text(scenario.x0)}, K = {K:g}, "
        f"pending sub-tasks {sorted(indices)}",
        f"status      {result.status}" + (f"  ({result.message})" if result.message else ""),
        f"solver      {result.solver}, {result.solve_time * 1e3:.1f} ms, {result.nodes} nodes, "
        f"gap {float(result.gap):.3g}",
    ]
    if not result.feasible:
        lines.append(
            f"infeasible  no input sequence reaches robustness {K:g}; the largest reachable "
            f"robustness is {number_text(result.max_robustness)}"
        )
        return "\n".join(lines)
    lines += [
        f"cost        {number_text(result.cost)}",
        f"robustness  {number_text(result.robustness)} (as constrained, x_t fixed: "
        f"{number_text(result.margin_robustness)})",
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
