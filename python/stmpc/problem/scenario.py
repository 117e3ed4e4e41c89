"""A scenario: dynamics, sets, task, cost, controller and simulation settings (DESIGN.md §4).

Scenarios are read from TOML by :func:`stmpc.io.scenario_file.load_scenario` or built
in Python with :class:`Scenario` directly. Nothing here is specific to any one scenario.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Literal

import numpy as np

from stmpc.geometry.polytope import HPolytope
from stmpc.problem.cost import Cost, QuadraticInputCost
from stmpc.problem.system import LinearSystem
from stmpc.spec.ast import Task
from stmpc.spec.normal_form import NormalForm, normalize

DisturbanceModel = Literal["uniform", "vertex", "zero", "adversarial"]


#: What ``ControllerSettings.interval_budget`` is relative to (DESIGN.md §3.10).
BUDGET_BASES = ("plan", "run")


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the self-triggered controller (Algorithm 1).

    ``K``: robustness threshold of Problem 1. ``T_max``: largest trigger interval.
    ``robust_first_step``: add the constraint of DESIGN.md §3.7 (on by default; off gives the
    paper's controller). ``solver``: ``"auto"`` (structured branch and bound when the cost is
    quadratic, SCIP otherwise), ``"bnb"`` or ``"scip"``. ``time_limit`` (s) and ``gap``
    (relative) are passed to the solver. ``interval_aware``: plan for the interval (DESIGN.md
    §3.10): at each trigger choose, among the plans within cost ``(1 + interval_budget)·J*``,
    one that earns a longer trigger interval (off by default; needs the robust first step).
    ``interval_budget_basis``: what the budget is relative to — ``"run"`` (the default: the
    run's projected cost, the cost already applied plus ``J*``) or ``"plan"`` (Problem 1's
    optimum ``J*`` at the trigger).
    """

    K: float = 0.15
    T_max: int = 5
    robust_first_step: bool = True
    solver: Literal["auto", "bnb", "scip"] = "auto"
    time_limit: float = 60.0
    gap: float = 1e-9
    interval_aware: bool = False
    interval_budget: float = 0.3
    interval_budget_basis: Literal["plan", "run"] = "run"


@dataclass(frozen=True)
class SimulationSettings:
    """How closed-loop runs are simulated: disturbance model, number of runs, base seed."""

    disturbance: DisturbanceModel = "uniform"
    runs: int = 20
    seed: int = 0


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything one needs to plan and run: ``x_{t+1} = A x + B u + w`` on ``X``, ``U``, ``W``,
    the task over the horizon ``T``, the cost and the default settings.

    ``regions`` names state formulae of the task for plots (e.g. ``{"A1": "z in [12, 14]"}``).
    """

    name: str
    system: LinearSystem
    X: HPolytope
    U: HPolytope
    W: HPolytope
    x0: np.ndarray
    horizon: int
    task: Task
    cost: Cost = field(default_factory=QuadraticInputCost)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    regions: dict[str, str] = field(default_factory=dict)
    source: dict = field(default_factory=dict)

    @cached_property
    def normal_form(self) -> NormalForm:
        """The task's :class:`~stmpc.spec.normal_form.NormalForm` over this state and horizon."""
        return normalize(self.task, self.system.n, self.horizon)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order."""
        return self.system.state_names

    def with_settings(self, **controller: object) -> Scenario:
        """A copy with some controller settings replaced (``K=…``, ``T_max=…``, …)."""
        return replace(self, controller=replace(self.controller, **controller))

    def model_hash(self) -> str:
        """SHA-256 of everything the feasible sets depend on (dynamics, X, U, W, task, T).

        The task enters in its canonical printed form, so spellings of the same task agree.
        """
        from stmpc.spec.printing import format_task

        payload = {
            "A": self.system.A.tolist(),
            "B": self.system.B.tolist(),
            "X": self.X.to_dict(),
            "U": self.U.to_dict(),
            "W": self.W.to_dict(),
            "T": self.horizon,
            "task": format_task(self.task, self.state_names),
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()
