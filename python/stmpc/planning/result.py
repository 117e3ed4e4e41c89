"""Settings and result of one Problem 1 solve (paper §III, DESIGN.md §2, §3.3)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from stmpc.problem.enums import SOLVERS

PlanStatus = Literal["optimal", "time_limit", "infeasible", "no_solution", "error"]


@dataclass(frozen=True)
class PlannerSettings:
    """How Problem 1 is solved.

    ``solver``: ``"bnb"`` (the exact branch and bound of :mod:`stmpc.planning.bnb`, QP
    nodes, for a quadratic cost; :mod:`stmpc.planning.l1_bnb`, LP nodes, for an L1 cost),
    ``"scip"`` (the big-M MIQP/MILP of :mod:`stmpc.planning.scip_adapter`) or ``"auto"``
    (bnb). ``time_limit``: seconds for the whole call. ``gap``: relative optimality gap
    at which the search stops (a node is pruned when its bound is within ``gap`` of the
    incumbent). ``verbose``: let the solver print its log (SCIP only).
    """

    solver: Literal["auto", "bnb", "scip"] = "auto"
    time_limit: float = 60.0
    gap: float = 1e-9
    verbose: bool = False

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be 'auto', 'bnb' or 'scip', got {self.solver!r}")
        if not self.time_limit > 0:
            raise ValueError(f"time_limit must be positive, got {self.time_limit}")
        if not self.gap >= 0:
            raise ValueError(f"gap must be nonnegative, got {self.gap}")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """The answer to Problem 1 at ``(t, x_t, I, K)``.

    * ``status``: ``"optimal"``; ``"time_limit"`` (stopped early, the incumbent is returned);
      ``"infeasible"`` (no input sequence reaches margin ``K``; the inputs are those of the
      max-robustness solve); ``"no_solution"`` (stopped early without any); ``"error"``.
    * ``inputs`` ``(N, m)`` with ``N = T − t`` and ``states`` ``(N+1, n)``, the nominal rollout
      from ``x_t`` (``nan`` when there is no solution).
    * ``cost``: ``J`` of the inputs. ``robustness``: ρ of the I-remaining formula on the
      nominal states (:func:`~stmpc.semantics.robustness.remaining_robustness`).
      ``margin_robustness``: the quantity constrained ``≥ K`` — the same ρ with the predicate
      values at the observed instant raised by ``K`` (DESIGN.md §3.6).
    * ``max_robustness``: ``nan`` unless infeasible; then the largest margin for which
      Problem 1 is feasible (``message`` says when the margin had to be applied at ``t`` too).
    * ``solve_time``: seconds (``time.perf_counter``) from the call to the end of the solves,
      building included. ``solver``: ``"bnb"`` or ``"scip"``. ``nodes``: QPs solved (bnb) or
      SCIP nodes. ``gap``: relative optimality gap at the end. ``message``: details.
    """

    status: PlanStatus
    inputs: np.ndarray
    states: np.ndarray
    cost: float
    robustness: float
    margin_robustness: float
    max_robustness: float
    solve_time: float
    solver: str
    nodes: int
    gap: float
    message: str = ""

    @property
    def feasible(self) -> bool:
        """Whether the inputs satisfy Problem 1's constraints (optimal or time-limited)."""
        return self.status in ("optimal", "time_limit")
