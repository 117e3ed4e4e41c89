"""The planner's DAQP adapter (imported lazily): dense convex QPs for the branch and bound.

DAQP solves ``min ½ uᵀHu + fᵀu`` s.t. ``blower ≤ [u; A u] ≤ bupper`` with a dual active-set
method; ``H`` must be positive definite. Exit flag 1 is optimal, negative flags are failures
(−1: infeasible).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.errors import SolverError

PRIMAL_TOL = 1e-10
"""Primal feasibility tolerance handed to DAQP (its default, 1e-6, is too loose here)."""

INFEASIBLE = -1

NO_BOUND = 1e30
"""DAQP's default ``fval_bound`` (no bound on the objective)."""

ACTIVE_UPPER = 1
"""DAQP's sense flag of a constraint active at its upper bound (a warm-start working set)."""

ACTIVE_LOWER = 3
"""DAQP's sense flags of a constraint active at its lower bound (active | lower)."""


@dataclass(frozen=True)
class QPSolution:
    """One QP answer: ``status`` 1 (optimal) or −1 (infeasible); ``u`` and ``value`` are
    ``½ uᵀHu + fᵀu`` at the optimum (``nan`` when infeasible)."""

    status: int
    u: np.ndarray
    value: float
    active: np.ndarray | None = None


class RowSwitchedQP:
    """``min ½ uᵀHu + fᵀu`` s.t. ``lower ≤ u ≤ upper`` and ``A[r]·u ≤ b[r]`` for the rows
    switched on, the others given an infinite bound; one DAQP workspace reused across solves.

    ``H`` ``(d, d)`` positive definite, or ``None`` for a linear program (DAQP then solves it
    by proximal-point iterations, to its tolerances); ``A`` ``(R, d)``, ``lower``/``upper``
    ``(d,)`` finite. A solve starts from an empty working set unless it is handed the
    working set of a solution whose rows are all still switched on (a parent node's, in the
    branch and bound, where a child only adds rows): in DAQP 0.11 a warm start from a working
    set holding a row since switched off returned ``nan``.
    """

    def __init__(self, H: np.ndarray | None, f: np.ndarray, A: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray):
        import daqp

        self._daqp = daqp
        self._H = None if H is None else np.ascontiguousarray(H, dtype=float)
        self._f = np.ascontiguousarray(f, dtype=float)
        self._A = np.ascontiguousarray(A, dtype=float)
        self._d = self._f.shape[0]
        r = self._A.shape[0]
        self._bupper = np.concatenate([np.asarray(upper, dtype=float), np.full(r, np.inf)])
        self._blower = np.concatenate([np.asarray(lower, dtype=float), np.full(r, -np.inf)])
        self.solves = 0
        self._sense = np.zeros(self._bupper.shape[0], dtype=np.int32)
        self._bound = np.inf
        self._f_nonzero = bool(np.any(self._f))
        self._model = None
        if self._H is None:  # DAQP 0.11's Model.setup rejects H = None: solve afresh each time
            return
        self._model = daqp.Model()
        flag, _ = self._model.setup(self._H, self._f, self._A, self._bupper, self._blower)
        if flag < 0:
            raise SolverError(f"DAQP setup failed with exit flag {flag}")
        settings = self._model.settings
        settings["primal_tol"] = PRIMAL_TOL
        self._model.settings = settings

    def set_linear(self, f: np.ndarray) -> None:
        """Replace the linear term ``f`` ``(d,)`` (a state cost's, per solve); a no-op when
        it is unchanged."""
        f = np.ascontiguousarray(f, dtype=float)
        if np.array_equal(f, self._f):
            return
        self._f = f
        self._f_nonzero = bool(np.any(f))
        if self._model is not None:
            self._model.update(f=self._f)

    def solve(self, row_upper: np.ndarray, warm: np.ndarray | None = None,
              bound: float = np.inf) -> QPSolution:
        """Solve with ``A u ≤ row_upper`` (``+∞`` switches a row off); shape ``(R,)``.

        ``warm``: the ``active`` array of an earlier solution whose switched-on rows are all
        still switched on (a parent node's): DAQP starts from that working set. ``bound``:
        DAQP stops as soon as its dual objective, a lower bound on the optimum that grows at
        every iteration, exceeds it (its ``fval_bound``); the answer is then status −1, as
        for an infeasible QP: no solution below ``bound``. Used only when ``f = 0`` (checked
        against ``½ uᵀHu`` on this DAQP version; ignored otherwise).
        """
        bupper = self._bupper
        bupper[self._d:] = row_upper
        self.solves += 1
        if self._f_nonzero:  # fval_bound is not checked on this objective's scale: unused
            bound = np.inf
        if self._model is not None and bound != self._bound:
            settings = self._model.settings
            settings["fval_bound"] = bound if bound < np.inf else NO_BOUND
            self._model.settings = settings
            self._bound = bound
        if self._model is None:
            u, value, flag, _ = self._daqp.solve(self._H, self._f, self._A, bupper, self._blower,
                                                 primal_tol=PRIMAL_TOL)
        else:
            self._model.update(bupper=bupper, sense=self._sense if warm is None else warm)
            u, value, flag, info = self._model.solve()
            if flag == 1:
                lam = info["lam"]
                active = np.zeros(bupper.shape[0], dtype=np.int32)
                active[lam > 0] = ACTIVE_UPPER
                active[lam < 0] = ACTIVE_LOWER
                return QPSolution(1, np.array(u), float(value), active)
            if flag != INFEASIBLE and warm is not None:  # retry from an empty working set
                self._model.update(bupper=bupper, sense=self._sense)
                u, value, flag, _ = self._model.solve()
        if flag == 1:
            return QPSolution(1, np.array(u), float(value))
        if flag == INFEASIBLE:
            return QPSolution(INFEASIBLE, np.zeros(self._d), float("nan"))
        # anything else (cycling, iteration limit): retry from scratch once
        u, value, flag, _ = self._daqp.solve(self._H, self._f, self._A, bupper, self._blower,
                                             primal_tol=PRIMAL_TOL)
        if flag == 1:
            return QPSolution(1, np.array(u), float(value))
        if flag == INFEASIBLE:
            return QPSolution(INFEASIBLE, np.zeros(self._d), float("nan"))
        raise SolverError(f"DAQP failed on a node QP with exit flag {flag}")
