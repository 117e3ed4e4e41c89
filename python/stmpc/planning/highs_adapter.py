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
    """

    def __init__(self, c: np.ndarray, A: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                 G: np.ndarray, g: np.ndarray, n_out: int):
        import highspy

        self._hs = highspy
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("primal_feasibility_tolerance", FEAS_TOL)
        h.setOptionValue("dual_feasibility_tolerance", FEAS_TOL)
        h.setOptionValue("presolve", "off")  # keeps the basis valid from solve to solve
        n = c.shape[0]
        h.addVars(n, np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
        h.changeColsCost(n, np.arange(n, dtype=np.int32), np.asarray(c, dtype=float))
        self._n_switched = A.shape[0]
        self._add_rows(h, A, np.full(A.shape[0], np.inf))
        self._add_rows(h, G, np.asarray(g, dtype=float))
        self._h = h
        self._c = np.asarray(c, dtype=float)
        self._lower = np.asarray(lower, dtype=float)
        self._upper = np.asarray(upper, dtype=float)
        self._rows = np.vstack([A, G]).astype(float)
        self._current = np.full(A.shape[0], np.inf)
        self._n_out = n_out
        self._n = n
        self.solves = 0

    @staticmethod
    def _add_rows(h, M: np.ndarray, upper: np.ndarray) -> None:
        if M.shape[0] == 0:
            return
        rows, cols = np.nonzero(M)
        starts = np.searchsorted(rows, np.arange(M.shape[0])).astype(np.int32)
        h.addRows(M.shape[0], np.full(M.shape[0], -np.inf), np.minimum(upper, np.inf),
                  cols.size, starts, cols.astype(np.int32), M[rows, cols].astype(float))

    def nonbasic(self) -> tuple[np.ndarray, np.ndarray]:
        """``(columns, rows)`` outside HiGHS' current basis (the last solve's optimal one);
        rows index ``A`` then ``G``."""
        _, basic = self._h.getBasicVariables()
        basic = np.asarray(basic)
        cols = np.ones(self._n, dtype=bool)
        cols[basic[basic >= 0]] = False
        rows = np.ones(self._rows.shape[0], dtype=bool)
        rows[-basic[basic < 0] - 1] = False
        return np.flatnonzero(cols), np.flatnonzero(rows)

    def cone(self, z: np.ndarray, row_upper: np.ndarray,
             nonbasic: tuple[np.ndarray, np.ndarray]) -> VertexCone | None:
        """The cone of :mod:`stmpc.planning.vertex_cone` at the optimum ``z`` ``(n,)`` of the
        solve with ``row_upper`` whose :meth:`nonbasic` was ``nonbasic``; ``None`` when a
        nonbasic row is switched off or the cone is degenerate."""
        cols, rows = nonbasic
        switched = rows[rows < self._n_switched]
        if not np.all(np.isfinite(row_upper[switched])):
            return None
        return vertex_cone(self._c, self._lower, self._upper, self._rows, z, cols, rows)

    def solve(self, row_upper: np.ndarray, warm: object = None) -> QPSolution:
        """Solve with ``A z ≤ row_upper`` (``+∞`` switches a row off); ``warm`` is ignored
        (HiGHS starts from its last basis)."""
        changed = np.flatnonzero(row_upper != self._current)
        if changed.size:
            up = row_upper[changed]
            self._h.changeRowsBounds(changed.size, changed.astype(np.int32),
                                     np.full(changed.size, -np.inf), np.where(
                                         np.isfinite(up), up, np.inf))
            self._current = row_upper.copy()
        self.solves += 1
        self._h.run()
        status = self._h.getModelStatus()
        ms = self._hs.HighsModelStatus
        if status == ms.kOptimal:
            z = np.array(self._h.getSolution().col_value)
            value = float(self._h.getInfo().objective_function_value)
            return QPSolution(1, z[:self._n_out], value)
        if status == ms.kInfeasible:
            return QPSolution(INFEASIBLE, np.zeros(self._n_out), float("nan"))
        # anything else: once more from scratch
        self._h.clearSolver()
        self._h.run()
        status = self._h.getModelStatus()
        if status == ms.kOptimal:
            z = np.array(self._h.getSolution().col_value)
            return QPSolution(1, z[:self._n_out],
                              float(self._h.getInfo().objective_function_value))
        if status == ms.kInfeasible:
            return QPSolution(INFEASIBLE, np.zeros(self._n_out), float("nan"))
        text = self._h.modelStatusToString(status)
        raise SolverError(f"HiGHS failed on a node LP with status {text}")
