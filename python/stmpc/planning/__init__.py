"""Problem 1 (paper §III): the open-loop STL optimiser, its encoding and its solvers.

``plan(scenario, t, x, indices, K)`` is the entry verb; :class:`PlannerSettings` chooses the
solver (the exact branch and bound over DAQP QPs, or SCIP) and :class:`PlanResult` is the
answer. Solvers are imported only when used.
"""

from stmpc.planning.planner import Planner, plan, planner_for
from stmpc.planning.result import PlannerSettings, PlanResult, PlanStatus
from stmpc.problem.cost import Cost, L1InputCost, QuadraticInputCost

__all__ = [
    "Cost",
    "L1InputCost",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "PlannerSettings",
    "QuadraticInputCost",
    "plan",
    "planner_for",
]
