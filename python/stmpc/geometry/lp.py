"""Linear programmes through HiGHS: the only module that imports :mod:`highspy`.

``solve_lp`` minimises ``c·x`` subject to ``A_ub x ≤ b_ub``, ``A_eq x = b_eq`` and variable
bounds. The geometry code solves many tiny LPs (2–10 variables, 5–50 rows), so the fixed cost
per solve is what matters. Measured on the project machine (``scripts/bench_geometry.py``,
2-D and 6-D Chebyshev LPs): ``scipy.optimize.linprog(method="highs")`` costs 1.1–1.7 ms per
tiny LP, HiGHS driven directly 50–300 µs depending on the machine's load (4–10× faster). This
module therefore drives HiGHS directly: one ``Highs`` object per thread, reused for every
solve (``clearModel`` + ``addCols``/``addRows``), with output off, presolve off and one thread
(HiGHS' parallel scheduler alone costs ~50 µs per run on tiny LPs). The solver object carries
no result from one call to the next; every call is a fresh model.

Failures are never answers: a solve that ends in numerical trouble, a limit or any status other
than optimal/infeasible/unbounded is retried once with presolve on, and then reported as
``status == "error"``. Callers must take the safe reading for their purpose (see
:mod:`stmpc.geometry.ops`, which raises :class:`~stmpc.errors.SolverError` instead of guessing).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

LPStatus = Literal["optimal", "infeasible", "unbounded", "error", "skipped"]

_local = threading.local()
_EMPTY_INT = np.zeros(0, dtype=np.int32)
_EMPTY_FLOAT = np.zeros(0)


@dataclass(frozen=True, eq=False)
class LPResult:
    """Outcome of ``min c·x`` (:func:`solve_lp`).

    ``status`` is one of ``"optimal"``, ``"infeasible"``, ``"unbounded"``, ``"error"``.
    ``x`` has shape ``(n,)``: the minimiser when optimal, NaN otherwise. ``value`` is ``c·x*``
    when optimal, ``+inf`` when infeasible, ``−inf`` when unbounded and NaN on error.
    """

    status: LPStatus
    x: np.ndarray
    value: float

    @property
    def ok(self) -> bool:
        """Whether the LP was solved to optimality."""
        return self.status == "optimal"


def _solver():
    """The calling thread's HiGHS object (created on first use, output silenced)."""
    h = getattr(_local, "highs", None)
    if h is None:
        try:  # the bare core object: no banner, no callback machinery
            from highspy._core import _Highs as Highs
        except ImportError:  # pragma: no cover - other highspy layouts
            from highspy import Highs
        h = Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        # threads = 0 (HiGHS' default): accept the process-wide task scheduler whatever its
        # size. HiGHS keeps one scheduler per process; an object asking for another thread
        # count than the first one initialised refuses to run ("the scheduler has already
        # been initialized"), so threads = 1 broke every LP after any other HiGHS user.
        h.setOptionValue("threads", 0)
        h.setOptionValue("presolve", "off")
        _local.highs = h
        from highspy import _core

        if _core.kHighsInf != np.inf:  # pragma: no cover - bounds are passed as IEEE ±inf
            raise ImportError("stmpc.geometry.lp expects HiGHS' infinity to be IEEE inf")
        _local.error = _core.HighsStatus.kError
        _local.status = {
            _core.HighsModelStatus.kOptimal: "optimal",
            _core.HighsModelStatus.kInfeasible: "infeasible",
            _core.HighsModelStatus.kUnbounded: "unbounded",
            _core.HighsModelStatus.kUnboundedOrInfeasible: "unbounded_or_infeasible",
        }
    return h


def _bounds_arrays(bounds, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper variable bounds of shape ``(n,)`` (``±inf`` where absent)."""
    if bounds is None:
        return np.full(n, -np.inf), np.full(n, np.inf)
    pairs = list(bounds)
    if len(pairs) == 2 and all(v is None or np.isscalar(v) for v in pairs):
        pairs = [pairs] * n
    if len(pairs) != n or any(len(p) != 2 for p in pairs):
        raise ValueError(f"bounds must be one (lo, hi) pair or {n} pairs")
    lo = np.array([-np.inf if p[0] is None else p[0] for p in pairs], dtype=float)
    hi = np.array([np.inf if p[1] is None else p[1] for p in pairs], dtype=float)
    return lo, hi


def _run(c, A, row_lo, row_hi, lo, hi) -> tuple[str, np.ndarray]:
    """Load the model into the thread's solver, run it and return ``(status, x)``."""
    h = _solver()
    m, n = A.shape
    h.clearModel()
    loaded = h.addCols(n, c, lo, hi, 0, _EMPTY_INT, _EMPTY_INT, _EMPTY_FLOAT)
    if m and loaded != _local.error:
        loaded = h.addRows(m, row_lo, row_hi, m * n, np.arange(0, m * n, n, dtype=np.int32),
                           np.tile(np.arange(n, dtype=np.int32), m), A.ravel())
    if loaded == _local.error:  # HiGHS refused the data (e.g. |a_ij| ≥ 1e15); a warning
        # (entries below 1e-9 dropped) is not a refusal
        return "error", np.full(n, np.nan)
    h.run()
    status = _local.status.get(h.getModelStatus(), "error")
    if status == "error":  # one retry with presolve on, then give up honestly
        h.setOptionValue("presolve", "on")
        try:
            h.clearSolver()
            h.run()
            status = _local.status.get(h.getModelStatus(), "error")
        finally:
            h.setOptionValue("presolve", "off")
    if status == "unbounded_or_infeasible":
        # decide feasibility with a zero objective
        h.changeColsCost(n, np.arange(n, dtype=np.int32), np.zeros(n))
        h.clearSolver()
        h.run()
        feas = _local.status.get(h.getModelStatus(), "error")
        status = {"optimal": "unbounded", "infeasible": "infeasible"}.get(feas, "error")
    x = np.array(h.getSolution().col_value) if status == "optimal" else np.full(n, np.nan)
    return status, x


def solve_lp(
    c: np.ndarray,
    A_ub: np.ndarray | None,
    b_ub: np.ndarray | None,
    A_eq: np.ndarray | None = None,
    b_eq: np.ndarray | None = None,
    bounds: Sequence | None = None,
) -> LPResult:
    """Solve ``min c·x  s.t.  A_ub x ≤ b_ub,  A_eq x = b_eq,  lo ≤ x ≤ hi``.

    ``c`` has shape ``(n,)``, ``A_ub`` ``(m, n)``, ``b_ub`` ``(m,)``, ``A_eq`` ``(p, n)``,
    ``b_eq`` ``(p,)``. ``bounds`` is ``None`` (every variable free — unlike SciPy's default
    ``x ≥ 0``), one ``(lo, hi)`` pair for all variables, or ``n`` pairs; ``None`` or ``±inf``
    inside a pair means no bound. Entries of ``b_ub`` equal to ``+inf`` are no constraint.
    """
    c = np.ascontiguousarray(c, dtype=float).reshape(-1)
    n = c.size
    blocks_A, lo_rows, hi_rows = [], [], []
    if A_ub is not None and b_ub is not None and np.size(b_ub):
        bub = np.asarray(b_ub, dtype=float).reshape(-1)
        blocks_A.append(np.asarray(A_ub, dtype=float).reshape(bub.size, n))
        hi_rows.append(bub)
        lo_rows.append(np.full(bub.size, -np.inf))
    if A_eq is not None and b_eq is not None and np.size(b_eq):
        beq = np.asarray(b_eq, dtype=float).reshape(-1)
        blocks_A.append(np.asarray(A_eq, dtype=float).reshape(beq.size, n))
        hi_rows.append(beq)
        lo_rows.append(beq)
    if blocks_A:
        A = np.ascontiguousarray(np.vstack(blocks_A)) if len(blocks_A) > 1 else \
            np.ascontiguousarray(blocks_A[0])
        row_lo = np.concatenate(lo_rows)
        row_hi = np.concatenate(hi_rows)
    else:
        A, row_lo, row_hi = np.zeros((0, n)), np.zeros(0), np.zeros(0)
    lo, hi = _bounds_arrays(bounds, n)
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(A))) or np.isnan(
            np.concatenate([row_lo, row_hi, lo, hi])).any():
        return LPResult("error", np.full(n, np.nan), np.nan)
    if np.any(row_hi == -np.inf) or np.any(row_lo == np.inf) or np.any(lo > hi):
        return LPResult("infeasible", np.full(n, np.nan), np.inf)
    if n == 0:
        feasible = bool(np.all(row_lo <= 0.0) and np.all(row_hi >= 0.0))
        return (LPResult("optimal", np.zeros(0), 0.0) if feasible
                else LPResult("infeasible", np.zeros(0), np.inf))
    status, x = _run(c, A, row_lo, row_hi, lo, hi)
    if status == "optimal":
        value = float(c @ x)
    else:
        value = {"infeasible": np.inf, "unbounded": -np.inf}.get(status, np.nan)
    return LPResult(status, x, value)  # type: ignore[arg-type]


def maximize_many(
    A_ub: np.ndarray, b_ub: np.ndarray, directions: np.ndarray,
    stop_above: np.ndarray | None = None,
) -> tuple[np.ndarray, tuple[LPStatus, ...]]:
    """``max_{A_ub x ≤ b_ub} d_k·x`` for every row ``d_k`` of ``directions`` ``(k, n)``.

    One model is loaded and only the objective changes between solves (warm start), which is
    about twice as fast as ``k`` separate :func:`solve_lp` calls. Returns the values ``(k,)``
    (``+inf`` unbounded, ``−inf`` infeasible, NaN on error) and the statuses. With
    ``stop_above`` ``(k,)``, the solves stop after the first direction whose optimum exceeds
    its threshold (a containment test needs no more); the rest stay NaN with status
    ``"skipped"``.
    """
    D = np.atleast_2d(np.asarray(directions, dtype=float))
    A = np.ascontiguousarray(A_ub, dtype=float)
    b = np.asarray(b_ub, dtype=float).reshape(-1)
    k, n = D.shape
    values = np.full(k, np.nan)
    statuses: list[LPStatus] = []
    if k == 0:
        return values, ()
    first = solve_lp(-D[0], A, b)
    statuses.append(first.status)
    values[0] = -first.value if first.status != "error" else np.nan
    if first.status == "infeasible":
        return np.full(k, -np.inf), tuple(["infeasible"] * k)
    limit = None if stop_above is None else np.asarray(stop_above, dtype=float).reshape(k)
    if limit is not None and values[0] > limit[0]:
        return values, tuple(statuses + ["skipped"] * (k - 1))  # type: ignore[list-item]
    if first.status == "error":  # no shared model to warm-start from: solve each one
        for j in range(1, k):
            res = solve_lp(-D[j], A, b)
            statuses.append(res.status)
            values[j] = -res.value if res.status != "error" else np.nan
        return values, tuple(statuses)
    h = _solver()
    idx = np.arange(n, dtype=np.int32)
    for j in range(1, k):
        h.changeColsCost(n, idx, -D[j])
        h.run()
        status = _local.status.get(h.getModelStatus(), "error")
        if status == "optimal":
            values[j] = float(D[j] @ np.array(h.getSolution().col_value))
        else:  # anything unusual: solve this direction from scratch (retries, disambiguation)
            res = solve_lp(-D[j], A, b)
            status = res.status
            values[j] = -res.value if status != "error" else np.nan
        statuses.append(status)  # type: ignore[arg-type]
        if limit is not None and values[j] > limit[j]:
            statuses += ["skipped"] * (k - 1 - j)  # type: ignore[list-item]
            break
    return values, tuple(statuses)


def solve_sparse_lp(c: np.ndarray, A, row_lo: np.ndarray, row_hi: np.ndarray,
                    lo: np.ndarray, hi: np.ndarray, presolve: bool = True,
                    scale: bool = True, time_limit: float | None = None,
                    dantzig: bool = False) -> LPResult:
    """``min c·x  s.t.  row_lo ≤ A x ≤ row_hi,  lo ≤ x ≤ hi`` with a sparse ``A``.

    ``A`` is anything :func:`scipy.sparse.csr_matrix` accepts, shape ``(m, n)``; the other
    arrays have shapes ``(n,)`` and ``(m,)`` (``±inf``: no bound). For the few large,
    structured LPs of the geometry (thousands of variables, mostly zero coefficients), which
    :func:`solve_lp` would load densely; presolve is on by default here (it pays off at this
    size). ``scale=False`` turns off the simplex's scaling of rows and columns (HiGHS'
    ``simplex_scale_strategy = 0``): on the containment LPs of
    :mod:`stmpc.geometry.inner_preimage` it saves most iterations. ``dantzig=True`` prices the
    dual simplex by Dantzig's rule (``simplex_dual_edge_weight_strategy = 0``) instead of
    HiGHS' dual steepest edge: on those LPs at 12 states it ends optimal where the default
    stalls for seconds (``docs/DESIGN.md`` §5a). ``time_limit``: seconds after
    which HiGHS stops (status ``"error"``; a safety net for LPs that would end in a solve error
    anyway, since it makes the answer depend on the machine).
    Same statuses and retry policy as :func:`solve_lp`.
    """
    from scipy.sparse import csr_matrix

    M = csr_matrix(A, dtype=float)
    M.eliminate_zeros()
    c = np.ascontiguousarray(c, dtype=float).reshape(-1)
    m, n = M.shape
    row_lo, row_hi = np.asarray(row_lo, dtype=float), np.asarray(row_hi, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(M.data))) or np.isnan(
            np.concatenate([row_lo, row_hi, lo, hi])).any():
        return LPResult("error", np.full(n, np.nan), np.nan)
    h = _solver()
    h.clearModel()
    if presolve:
        h.setOptionValue("presolve", "on")
    if not scale:
        previous = h.getOptionValue("simplex_scale_strategy")
        previous = previous[1] if isinstance(previous, tuple) else previous
        h.setOptionValue("simplex_scale_strategy", 0)
    if dantzig:
        pricing = h.getOptionValue("simplex_dual_edge_weight_strategy")
        pricing = pricing[1] if isinstance(pricing, tuple) else pricing
        h.setOptionValue("simplex_dual_edge_weight_strategy", 0)
    if time_limit is not None:  # HiGHS compares its limit with the object's cumulative clock
        h.setOptionValue("time_limit", h.getRunTime() + float(time_limit))
    try:
        loaded = h.addCols(n, c, lo, hi, 0, _EMPTY_INT, _EMPTY_INT, _EMPTY_FLOAT)
        if m and loaded != _local.error:
            loaded = h.addRows(m, row_lo, row_hi, M.nnz, M.indptr[:-1].astype(np.int32),
                               M.indices.astype(np.int32), M.data)
        if loaded == _local.error:
            return LPResult("error", np.full(n, np.nan), np.nan)
        h.run()
        status = _local.status.get(h.getModelStatus(), "error")
        if status == "unbounded_or_infeasible":
            status = "error"
        x = np.array(h.getSolution().col_value) if status == "optimal" else np.full(n, np.nan)
    finally:
        h.setOptionValue("presolve", "off")
        if not scale:
            h.setOptionValue("simplex_scale_strategy", previous)
        if dantzig:
            h.setOptionValue("simplex_dual_edge_weight_strategy", pricing)
        if time_limit is not None:
            h.setOptionValue("time_limit", np.inf)
    value = float(c @ x) if status == "optimal" else \
        {"infeasible": np.inf, "unbounded": -np.inf}.get(status, np.nan)
    return LPResult(status, x, value)  # type: ignore[arg-type]


def maximize_many_with_duals(
    A_ub: np.ndarray, b_ub: np.ndarray, directions: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Like :func:`maximize_many` (warm-started, one model), also returning each maximiser
    ``(k, n)`` and the multipliers ``(k, m)`` of the rows (``λ ≥ 0`` with ``λ A_ub = d_k`` up
    to the solver's tolerance: a Farkas certificate of ``d_k·x ≤ λ b_ub`` on the polytope).
    The last value is ``False`` when some LP did not end optimal (then nothing is valid)."""
    D = np.atleast_2d(np.asarray(directions, dtype=float))
    A = np.ascontiguousarray(A_ub, dtype=float)
    b = np.asarray(b_ub, dtype=float).reshape(-1)
    k, n = D.shape
    m = A.shape[0]
    values, X, duals = np.full(k, np.nan), np.full((k, n), np.nan), np.zeros((k, m))
    if k == 0:
        return values, X, duals, True
    first = solve_lp(-D[0], A, b)
    if not first.ok:
        return values, X, duals, False
    h = _solver()
    idx = np.arange(n, dtype=np.int32)
    for j in range(k):
        if j:
            h.changeColsCost(n, idx, -D[j])
            h.run()
            if _local.status.get(h.getModelStatus(), "error") != "optimal":
                return values, X, duals, False
        sol = h.getSolution()
        X[j] = np.array(sol.col_value)
        values[j] = float(D[j] @ X[j])
        duals[j] = np.maximum(-np.array(sol.row_dual), 0.0)  # min −d·x: duals ≤ 0
    return values, X, duals, True


class IncrementalLP:
    """``min c·x  s.t.  A x ≤ b,  lo ≤ x ≤ hi`` where rows are added between solves, on a
    HiGHS object of its own (the dual simplex restarts from the previous basis: cutting-plane
    loops). Same statuses as :func:`solve_lp`."""

    def __init__(self, c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        try:
            from highspy._core import _Highs as Highs
        except ImportError:  # pragma: no cover - other highspy layouts
            from highspy import Highs
        _solver()  # the status tables
        self._h = h = Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        h.setOptionValue("threads", 0)  # the process-wide scheduler, see _solver
        h.setOptionValue("presolve", "off")  # presolve would discard the basis each run
        self.n = n = len(c)
        h.addCols(n, np.asarray(c, dtype=float), np.asarray(lo, dtype=float),
                  np.asarray(hi, dtype=float), 0, _EMPTY_INT, _EMPTY_INT, _EMPTY_FLOAT)

    def add_rows(self, A: np.ndarray, b: np.ndarray) -> None:
        """Append the rows ``A x ≤ b`` (``A`` ``(k, n)``)."""
        A = np.ascontiguousarray(A, dtype=float)
        k = A.shape[0]
        if k:
            self._h.addRows(k, np.full(k, -np.inf), np.asarray(b, dtype=float), k * self.n,
                            np.arange(0, k * self.n, self.n, dtype=np.int32),
                            np.tile(np.arange(self.n, dtype=np.int32), k), A.ravel())

    def solve(self) -> LPResult:
        """Run from the current basis."""
        h = self._h
        h.run()
        status = _local.status.get(h.getModelStatus(), "error")
        if status not in ("optimal", "infeasible", "unbounded"):
            status = "error"
        x = np.array(h.getSolution().col_value) if status == "optimal" else \
            np.full(self.n, np.nan)
        return LPResult(status, x, float(h.getInfo().objective_function_value)
                        if status == "optimal" else np.nan)  # type: ignore[arg-type]
