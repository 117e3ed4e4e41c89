"""The one module of the planner that imports HiGHS (``highspy``, imported lazily): the LP
nodes of the L1 branch and bound (:mod:`stmpc.planning.l1_bnb`).

HiGHS keeps its basis between ``run`` calls when only row bounds change, so every node LP
is a warm-started dual simplex from the basis of the node solved before it (in a depth-first
search: its parent or a sibling, which differ from it in a few rows).
"""

from __future__ import annotations

import numpy as np

from stmpc.errors import SolverError
from stmpc.planning.daqp_adapter import INFEASIBLE, QPSolution
from stmpc.planning.vertex_cone import VertexCone, vertex_cone

FEAS_TOL = 1e-9
"""HiGHS primal and dual feasibility tolerances (its defaults, 1e-7, are looser than the
branch and bound's row check)."""


class RowSwitchedLP:
    """``min cᵀz`` s.t. ``lower ≤ z ≤ upper``, ``A[r]·z ≤ b[r]`` for the rows switched on
    and the always-on rows ``G z ≤ g``; one HiGHS instance reused across solves.

    ``A`` ``(R, n)`` (switched by :meth:`solve`), ``G`` ``(q, n)``; the solution's ``u`` is
    the first ``n_out`` entries of ``z``; ``value`` is ``cᵀz``.

    ``lazy``: a row of ``A`` enters the HiGHS model only once an optimum violates it (then
    stays, switched on and off like the others): each solve is the LP over the rows admitted
    so far, re-solved (warm) with the switched-on rows its optimum violates added, until it
    violates none. That LP relaxes the node's, so its infeasibility is the node's, and an
    optimum that meets every switched-on row is the node's. A row switched off keeps the
    upper bound ``max_box a·z + 1 + ‖a‖₁`` (redundant: the same LP) rather than ``+∞``: a
    basis with that row nonbasic then stays dual feasible, and the next solve needs no dual
    phase 1 (planar N = 4: 10 % fewer instructions per search, callgrind). A HiGHS run
    costs about in proportion to the rows of its model (planar family, one axis block:
    0.09 ms at 60 rows, 0.21 ms at 250), and most rows of Problem 1 never bind.
    """

    def __init__(self, c: np.ndarray, A: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                 G: np.ndarray, g: np.ndarray, n_out: int, lazy: bool = False):
        import highspy

        self._optimal = highspy.HighsModelStatus.kOptimal
        self._infeasible = highspy.HighsModelStatus.kInfeasible
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("primal_feasibility_tolerance", FEAS_TOL)
        h.setOptionValue("dual_feasibility_tolerance", FEAS_TOL)
        h.setOptionValue("presolve", "off")  # keeps the basis valid from solve to solve
        n = c.shape[0]
        h.addVars(n, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
        h.changeColsCost(n, np.arange(n, dtype=np.int32), np.asarray(c, dtype=float))
        self._A = np.asarray(A, dtype=float)
        # a row switched off keeps a finite upper bound no point of the box reaches (a
        # redundant row: the same LP), so that a basis at it stays dual feasible
        self._off = (np.maximum(self._A * np.asarray(lower, dtype=float),
                                self._A * np.asarray(upper, dtype=float)).sum(axis=1)
                     + 1.0 + np.abs(self._A).sum(axis=1))
        self._add_rows(h, G, np.asarray(g, dtype=float))
        self._n_fixed = G.shape[0]
        self._h = h
        self._c = np.asarray(c, dtype=float)
        self._lower = np.asarray(lower, dtype=float)
        self._upper = np.asarray(upper, dtype=float)
        self._rows = np.asarray(G, dtype=float).reshape(-1, n)  # the model's rows, in order
        self._admitted = np.zeros(0, dtype=np.int64)  # model row n_fixed + k is A row [k]
        self._slot = np.full(A.shape[0], -1, dtype=np.int64)  # A row -> model row (-1: out)
        self._current = np.full(A.shape[0], np.inf)
        self._n_out = n_out
        self._n = n
        self.solves = 0
        if not lazy:
            self._admit(np.arange(A.shape[0]), np.full(A.shape[0], np.inf))

    @staticmethod
    def _add_rows(h, M: np.ndarray, upper: np.ndarray) -> None:
        if M.shape[0] == 0:
            return
        rows, cols = np.nonzero(M)
        starts = np.searchsorted(rows, np.arange(M.shape[0])).astype(np.int32)
        h.addRows(M.shape[0], np.full(M.shape[0], -np.inf), np.minimum(upper, np.inf),
                  cols.size, starts, cols.astype(np.int32), M[rows, cols].astype(float))

    def _admit(self, new: np.ndarray, upper: np.ndarray) -> None:
        """Add the rows ``new`` of ``A`` to the model with the upper bounds ``upper``."""
        self._slot[new] = self._n_fixed + self._admitted.shape[0] + np.arange(new.shape[0])
        self._admitted = np.concatenate([self._admitted, new])
        self._rows = np.vstack([self._rows, self._A[new]])
        self._add_rows(self._h, self._A[new], np.where(upper < np.inf, upper, self._off[new]))
        self._current[new] = upper

    def basis(self) -> np.ndarray:
        """HiGHS' basic variables after the last solve (its optimal basis): a column ``j ≥ 0``
        or a model row ``i`` as ``−1 − i`` (``G``'s rows, then the admitted rows of ``A`` in
        their order); what :meth:`cone` needs of that solve."""
        return self._h.getBasicVariables()[1]

    def cone(self, z: np.ndarray, row_upper: np.ndarray, basic: np.ndarray
             ) -> VertexCone | None:
        """The cone of :mod:`stmpc.planning.vertex_cone` at the optimum ``z`` ``(n,)`` of the
        solve with ``row_upper`` whose :meth:`basis` was ``basic`` (rows admitted since come
        after its rows); ``None`` when a nonbasic row is switched off or the cone is
        degenerate (a row switched off keeps a bound beyond the box: never tight at an
        optimum)."""
        cols = np.ones(self._n, dtype=bool)
        cols[basic[basic >= 0]] = False
        rows = np.ones(self._rows.shape[0], dtype=bool)
        rows[-basic[basic < 0] - 1] = False
        cols, rows = np.flatnonzero(cols), np.flatnonzero(rows)
        switched = self._admitted[rows[rows >= self._n_fixed] - self._n_fixed]
        if not np.all(row_upper[switched] < np.inf):
            return None
        return vertex_cone(self._c, self._lower, self._upper, self._rows, z, cols, rows)

    def solve(self, row_upper: np.ndarray, warm: object = None) -> QPSolution:
        """Solve with ``A z ≤ row_upper`` (``+∞`` switches a row off); ``warm`` is ignored
        (HiGHS starts from its last basis)."""
        inside = self._slot >= 0
        changed = np.flatnonzero(inside & (row_upper != self._current))
        if changed.size:
            up = row_upper[changed]
            self._h.changeRowsBounds(changed.size, self._slot[changed].astype(np.int32),
                                     np.full(changed.size, -np.inf),
                                     np.where(up < np.inf, up, self._off[changed]))
            self._current[changed] = up
        self.solves += 1
        outside = ~inside & (row_upper < np.inf)
        while True:
            sol = self._run()
            if sol.status != 1 or not outside.any():
                break
            viol = outside & (self._A @ sol.u - row_upper > FEAS_TOL)
            if not viol.any():
                break
            new = np.flatnonzero(viol)
            self._admit(new, row_upper[new])
            outside &= ~viol
        if sol.status == 1 and self._n_out < self._n:
            return QPSolution(1, sol.u[:self._n_out], sol.value)
        return sol

    def _run(self) -> QPSolution:
        """One HiGHS run on the model as it stands: the whole ``z`` as ``u``."""
        h = self._h
        h.run()
        status = h.getModelStatus()
        if status != self._optimal and status != self._infeasible:  # once more from scratch
            h.clearSolver()
            h.run()
            status = h.getModelStatus()
        if status == self._optimal:
            return QPSolution(1, np.array(h.getSolution().col_value), h.getObjectiveValue())
        if status == self._infeasible:
            return QPSolution(INFEASIBLE, np.zeros(self._n), float("nan"))
        text = h.modelStatusToString(status)
        raise SolverError(f"HiGHS failed on a node LP with status {text}")

