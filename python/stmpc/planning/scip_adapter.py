"""The one module that imports PySCIPOpt (imported lazily): Problem 1 as a lean big-M MIQP.

From a :class:`~stmpc.planning.instance.Problem1Instance` (DESIGN.md §2, §4):

* the inputs ``u`` are continuous variables on the box of ``U``; every committed row is a
  linear constraint ``A[r]·u ≤ β[r]`` (the hard rows ``x ∈ X``, ``u ∈ U`` and the G rows);
* a binary ``δ_j`` per alternative of each disjunction, only where a disjunction remains
  after simplification: ``Σ_j δ_j = 1`` for a top-level disjunction, ``Σ_j δ_j = Σ δ_parent``
  for a nested one; a row used by the alternatives ``J`` of a disjunction becomes
  ``A[r]·u ≤ β[r] + M_r (1 − Σ_{j∈J} δ_j)``. The keep rows a U' shares between witness
  instants are written once, with the sum over every witness that needs them;
* ``M_r`` is the instance's bound on ``A[r]·u − β[r]`` (interval arithmetic of the row over
  the bounding box of ``X``, computed once by LPs, and over the box of ``U``) — as tight as a
  box allows, never an arbitrary constant; an unbounded row uses an indicator constraint;
* a quadratic cost ``Σ u_kᵀ R u_k`` (with state terms: ``½ uᵀHu + fᵀu + c`` of
  :mod:`stmpc.planning.cost_terms`) through an epigraph variable, an L1 cost
  ``Σ r·|u_k|`` through auxiliary variables ``a ≥ ±u``;
* the max-robustness problem (a MILP) maximises a margin variable ``ρ`` that replaces ``K``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stmpc.errors import SolverError
from stmpc.planning.instance import Problem1Instance
from stmpc.problem.cost import Cost, L1InputCost, QuadraticInputCost

COEF_TOL = 1e-14
"""Coefficients smaller than this (in absolute value) are dropped from a row."""

MIN_GAP = 1e-6
"""The smallest relative gap handed to SCIP (``limits/gap``): with 1e-9 the horizon family's
drone MIQP ran into the 60 s limit from T = 40 on, with 1e-6 it finished in 12 s at the same
optimum (``scripts/bench.py --section planner``). A smaller requested gap is raised to it."""

WRITE_FORMATS = (".lp", ".mps", ".cip")
"""File extensions :func:`write_model` accepts (SCIP picks the format from the extension)."""

FEASTOL = 1e-8
"""SCIP's feasibility tolerance (its default 1e-6 lets rows be violated by that much; 1e-9
made the drone's MIQP run into the time limit)."""


@dataclass(frozen=True)
class ScipOutcome:
    """``status`` "optimal", "infeasible", "time_limit" (incumbent kept), "no_solution";
    ``u`` ``(N·m,)``, ``objective`` (cost, or the margin for the max-robustness problem),
    ``nodes``, ``gap`` (SCIP's relative gap), ``message``."""

    status: str
    u: np.ndarray
    objective: float
    nodes: int
    gap: float
    message: str = ""


def solve_scip(inst: Problem1Instance, cost: Cost | None, *, time_limit: float = 60.0,
               gap: float = MIN_GAP, verbose: bool = False) -> ScipOutcome:
    """Solve ``inst`` with SCIP: minimise ``cost`` (fixed margin) or, when ``cost`` is
    ``None``, maximise the margin (``inst.margin`` must then be ``None``). The relative gap
    is ``max(gap, MIN_GAP)``.

    Raises :class:`~stmpc.errors.SolverError` on anything SCIP reports that is not an answer.
    """
    try:
        return _solve(inst, cost, time_limit, gap, verbose)
    except SolverError:
        raise
    except Exception as exc:  # SCIP raises plain exceptions on internal errors
        raise SolverError(f"SCIP failed: {type(exc).__name__}: {exc}") from exc


def _linexpr(coeffs: np.ndarray, variables: list) -> object:
    from pyscipopt import quicksum

    idx = np.flatnonzero(np.abs(coeffs) > COEF_TOL)
    return quicksum(float(coeffs[i]) * variables[i] for i in idx)


def write_model(inst: Problem1Instance, cost: Cost | None, path: str | Path) -> Path:
    """Write the MIQP (MILP for an L1 cost or ``cost=None``) of ``inst`` that :func:`solve_scip`
    solves to ``path`` (``.lp``, ``.mps`` or ``.cip``), for any other solver. The cost is the
    epigraph form of the module docstring. Raises :class:`ValueError` for another extension.
    """
    path = Path(path)
    if path.suffix.lower() not in WRITE_FORMATS:
        raise ValueError(f"cannot write a model to {path.name!r}: the extension must be one "
                         f"of {', '.join(WRITE_FORMATS)}")
    if not path.parent.is_dir():
        raise ValueError(f"cannot write a model to {str(path)!r}: no folder {str(path.parent)!r}")
    built = _build(inst, cost, 60.0, MIN_GAP, False)
    if isinstance(built, ScipOutcome):
        raise ValueError(f"Problem 1 has no model to write: {built.message}")
    model, _, _ = built
    model.writeProblem(str(path), trans=False, genericnames=False, verbose=False)
    return path


def _solve(inst: Problem1Instance, cost: Cost | None, time_limit: float, gap: float,
           verbose: bool) -> ScipOutcome:
    built = _build(inst, cost, time_limit, gap, verbose)
    if isinstance(built, ScipOutcome):
        return built
    model, u, d = built
    return _optimise(model, u, d)


def _build(inst: Problem1Instance, cost: Cost | None, time_limit: float, gap: float,
           verbose: bool) -> tuple | ScipOutcome:
    """``(model, input variables, N·m)``, or the outcome when a constant row is violated."""
    from pyscipopt import Model, quicksum

    model = Model("problem1")
    if not verbose:
        model.hideOutput()
    model.setParam("limits/time", float(time_limit))
    model.setParam("limits/gap", max(float(gap), MIN_GAP))
    model.setParam("numerics/feastol", FEASTOL)
    d = inst.n_vars
    u = [model.addVar(f"u{i}", lb=float(inst.u_lower[i]), ub=float(inst.u_upper[i]))
         for i in range(d)]
    maximise = cost is None
    if maximise:
        if inst.margin is not None:
            raise ValueError("maximising the margin needs an instance with a variable margin")
        lo, hi = inst.margin_bounds()
        rho = model.addVar("rho", lb=lo, ub=hi)
        margin_hi = hi
    else:
        if inst.margin is None:
            raise ValueError("a cost needs an instance with a fixed margin")
        rho = None
        margin_hi = inst.margin
    A, beta0, shift = inst.A, inst.beta0, inst.shift
    fixed = 0.0 if maximise else float(inst.margin)

    def row_lhs(r: int) -> object:
        expr = _linexpr(A[r], u)
        if maximise and shift[r]:
            expr = expr + float(shift[r]) * rho
        return expr

    def rhs(r: int) -> float:
        return float(beta0[r] - fixed * shift[r])

    for r in inst.base_rows:
        if not maximise or not shift[r]:
            if not np.any(np.abs(A[r]) > COEF_TOL):
                if rhs(r) < -1e-9:
                    return ScipOutcome("infeasible", np.zeros(d), np.nan, 0, np.nan,
                                       "a constant row is violated")
                continue
        model.addCons(row_lhs(r) <= rhs(r))
    tree = inst.tree
    deltas: list[list] = [[model.addVar(f"d{k}_{j}", vtype="B") for j in range(len(alts))]
                          for k, alts in enumerate(tree.alternatives)]
    parents: dict[int, list] = {}
    for k, alts in enumerate(tree.alternatives):
        for j, (_, subs) in enumerate(alts):
            for s in subs:
                parents.setdefault(s, []).append(deltas[k][j])
    big_m = inst.viol0 + shift * margin_hi
    for k, alts in enumerate(tree.alternatives):
        if k in parents:
            model.addCons(quicksum(deltas[k]) == quicksum(parents[k]))
        else:
            model.addCons(quicksum(deltas[k]) == 1)
        users: dict[int, list] = {}
        for j, (rows, _) in enumerate(alts):
            for r in rows:
                users.setdefault(int(r), []).append(deltas[k][j])
        for r, ds in users.items():
            if np.isfinite(big_m[r]):
                if big_m[r] <= 0:  # the row holds for every admissible input
                    continue
                model.addCons(row_lhs(r) + float(big_m[r]) * quicksum(ds)
                              <= rhs(r) + float(big_m[r]))
            else:
                on = model.addVar(f"on{k}_{r}", vtype="B")
                model.addCons(on == quicksum(ds))
                model.addConsIndicator(row_lhs(r) <= rhs(r), binvar=on)
    if maximise:
        model.setObjective(rho, sense="maximize")
    elif isinstance(cost, QuadraticInputCost) and cost.has_state_terms:
        _state_cost_objective(model, u, inst, cost)
    elif isinstance(cost, QuadraticInputCost):
        R = cost.weight(inst.m)
        H = np.kron(np.eye(inst.steps), R)
        H = 0.5 * (H + H.T)
        epi = model.addVar("J", lb=0.0)
        nz = np.argwhere(np.abs(H) > COEF_TOL)
        model.addCons(quicksum(float(H[i, j]) * u[i] * u[j] for i, j in nz) <= epi)
        model.setObjective(epi, sense="minimize")
    elif isinstance(cost, L1InputCost):
        w = np.tile(cost.weight(inst.m), inst.steps)
        a = [model.addVar(f"a{i}", lb=0.0) for i in range(d)]
        for i in range(d):
            model.addCons(a[i] >= u[i])
            model.addCons(a[i] >= -u[i])
        model.setObjective(quicksum(float(w[i]) * a[i] for i in range(d)), sense="minimize")
    else:
        raise ValueError(f"unsupported cost {type(cost).__name__}")
    return model, u, d


def _state_cost_objective(model, u: list, inst: Problem1Instance,
                          cost: QuadraticInputCost) -> None:
    """The epigraph ``½ uᵀHu + fᵀu + c ≤ J`` of a cost with state terms, in the condensed
    inputs (:mod:`stmpc.planning.cost_terms`), and ``min J``."""
    from pyscipopt import quicksum

    from stmpc.planning.cost_terms import quadratic_form

    if inst.dynamics is None:
        raise ValueError("a cost with state terms needs the instance's condensed dynamics")
    form = quadratic_form(cost, inst.dynamics, inst.x)
    H = 0.25 * (form.H + form.H.T)
    epi = model.addVar("J", lb=None)  # J >= 0, but rounding may put c + ... a hair below
    nz = np.argwhere(np.abs(H) > COEF_TOL)
    quad = quicksum(float(H[i, j]) * u[i] * u[j] for i, j in nz)
    model.addCons(quad + _linexpr(form.f, u) + float(form.c) <= epi)
    model.setObjective(epi, sense="minimize")


def _optimise(model, u: list, d: int) -> ScipOutcome:
    """Run SCIP on a built model and read the answer."""
    model.optimize()
    status = model.getStatus()
    nodes = int(model.getNTotalNodes())
    n_sols = model.getNSols()
    if status in ("infeasible", "inforunbd"):
        return ScipOutcome("infeasible", np.zeros(d), np.nan, nodes, np.nan)
    if n_sols == 0:
        if status in ("timelimit", "userinterrupt", "nodelimit", "memlimit", "gaplimit"):
            return ScipOutcome("no_solution", np.zeros(d), np.nan, nodes, np.nan,
                               f"SCIP stopped ({status}) without a solution")
        raise SolverError(f"SCIP ended with status {status!r} and no solution")
    sol = model.getBestSol()
    values = np.array([model.getSolVal(sol, v) for v in u])
    objective = float(model.getSolObjVal(sol))
    out_gap = float(model.getGap())
    if status == "optimal":
        return ScipOutcome("optimal", values, objective, nodes, out_gap)
    if status in ("timelimit", "gaplimit", "userinterrupt", "nodelimit", "memlimit"):
        kind = "optimal" if status == "gaplimit" else "time_limit"
        return ScipOutcome(kind, values, objective, nodes, out_gap, f"SCIP status {status}")
    raise SolverError(f"SCIP ended with status {status!r}")
