"""stmpc: self-triggered model predictive control under signal temporal logic tasks.

The method is the one of "Self-Triggered Model Predictive Control for Signal Temporal Logic
Tasks"; the definitions it relies on are made precise in the project's design notes. Importing
this package is cheap: the main objects below are imported on first use, and solvers and
optional backends only when used.

The main objects, importable from ``stmpc`` itself::

    problem = stmpc.load_problem("scenarios/drone.toml")
    ctl = stmpc.SelfTriggeredController(problem, K=0.05, T_max=5)
    d = ctl.start(problem.x0)            # a Decision: .inputs (τ × m), .tau, .next_t, …
    while d.next_t < problem.horizon:
        x = my_plant.apply(d.inputs)     # the user's plant
        d = ctl.measure(d.next_t, x)
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from stmpc.errors import ScenarioError, SolverError, SpecError, StmpcError

__version__ = "0.1.0"

#: Lazily imported public names: name -> module.
_LAZY = {
    "Problem": "stmpc.problem",
    "Box": "stmpc.problem",
    "Polytope": "stmpc.problem",
    "Quadratic": "stmpc.problem",
    "L1": "stmpc.problem",
    "Scenario": "stmpc.problem.scenario",
    "ControllerSettings": "stmpc.problem.scenario",
    "load_problem": "stmpc.io.scenario_file",
    "load_scenario": "stmpc.io.scenario_file",
    "SelfTriggeredController": "stmpc.control.closed_loop",
    "PeriodicController": "stmpc.control.closed_loop",
    "OpenLoopController": "stmpc.control.closed_loop",
    "Decision": "stmpc.control.closed_loop",
    "RunOptions": "stmpc.control.closed_loop",
    "simulate": "stmpc.control.simulate",
    "Plant": "stmpc.control.plant",
    "LinearPlant": "stmpc.control.plant",
    "CallablePlant": "stmpc.control.plant",
    "ReplayPlant": "stmpc.control.plant",
    "RunResult": "stmpc.control.results",
    "LinearSystem": "stmpc.problem.system",
    "HPolytope": "stmpc.geometry.polytope",
    "plan": "stmpc.planning",
}

__all__ = ["ScenarioError", "SolverError", "SpecError", "StmpcError", "__version__",
           *sorted(_LAZY)]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stmpc' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
