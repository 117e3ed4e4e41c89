"""Small dense LPs by DAQP, for the decisions of the set code whose errors can only cost
quality, never soundness (imported lazily; the other LPs stay on HiGHS, :mod:`stmpc.geometry.lp`).

``max_{A x ≤ b} d·x`` as DAQP's ``min ½ xᵀ0x − d·x`` (an LP: DAQP solves it by proximal-point
iterations of its dual active-set method, in C) costs ~25 µs on the polytopes of the feasible
sets against ~200–600 µs through HiGHS, whose fixed cost per solve dominates LPs of 8 variables
and 60 rows; the optima agree to ~1e-9 (``tests/geometry/test_dense_lp.py``).

Its optima are used where a wrong answer keeps or drops a member of a union of inner sets:
pruning a member that another contains (a wrong "contained" drops a member: the union shrinks,
still inner) and the bounding boxes that rank members and give the pruning's witness points.
Where a set is certified (redundancy drops, the box of the pre-image's certificate) only
:func:`support_bounds` and :func:`box_bounds` are used: upper bounds by weak duality from DAQP's
multipliers that do not depend on its accuracy, HiGHS where they do not certify; beliefs stay
on HiGHS.
"""

from __future__ import annotations

import numpy as np

#: DAQP's exit flag of an optimal solve.
OPTIMAL = 1


def _lp_solver(A: np.ndarray, b: np.ndarray, directions: np.ndarray):
    """``(solve, A, b, D)``: the arrays as DAQP takes them and ``solve(d)``, DAQP's answer
    ``(x, value, flag, info)`` to ``max d·x`` over ``{A x ≤ b}`` (``min −d·x``, ``H = 0``)."""
    import daqp

    A = np.ascontiguousarray(A, dtype=float)
    b = np.ascontiguousarray(b, dtype=float).reshape(-1)
    D = np.atleast_2d(np.asarray(directions, dtype=float))
    H = np.zeros((D.shape[1], D.shape[1]))
    lower = np.full(b.shape[0], -1e30)
    sense = np.zeros(b.shape[0], dtype=np.int32)

    def solve(d: np.ndarray):
        return daqp.solve(H, np.ascontiguousarray(-d), A, b, lower, sense)

    return solve, A, b, D


def maximize_dense(A: np.ndarray, b: np.ndarray, directions: np.ndarray,
                   stop_above: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``max_{A x ≤ b} d_k·x`` for every row ``d_k`` of ``directions`` ``(k, n)``; ``A`` ``(m, n)``
    describes a bounded polytope. Returns the values ``(k,)``, the maximisers ``(k, n)`` and
    which solves ended optimal ``(k,)`` (elsewhere the value is NaN). With ``stop_above``
    ``(k,)``, the solves stop after the first optimum above its threshold (the rest NaN, not
    optimal)."""
    solve, A, b, D = _lp_solver(A, b, directions)
    k, n = D.shape
    values = np.full(k, np.nan)
    X = np.full((k, n), np.nan)
    ok = np.zeros(k, dtype=bool)
    for j in range(k):
        x, _, flag, _ = solve(D[j])
        if flag != OPTIMAL or not np.all(np.isfinite(x)):
            continue
        X[j], values[j], ok[j] = x, float(D[j] @ x), True
        if stop_above is not None and values[j] > stop_above[j]:
            break
    return values, X, ok


def _dual_bound(solve, A: np.ndarray, b: np.ndarray, d: np.ndarray):
    """``(d·x, λ_S·b_S, |r|)`` for ``max d·x`` over ``{A x ≤ b}``: DAQP's maximiser ``x``, and
    from its active rows ``S`` the multipliers ``λ_S`` re-solved from ``λ_S A_S = d`` (a square
    solve at a vertex, least squares otherwise) with the rounding residual
    ``r = λ_S A_S − d``; the last two ``None`` when ``λ_S`` is not nonnegative (no
    certificate), the whole ``None`` when DAQP fails."""
    x, _, flag, info = solve(d)
    lam = np.asarray(info.get("lam", ())) if isinstance(info, dict) else np.zeros(0)
    if flag != OPTIMAL or lam.shape != b.shape or not np.all(np.isfinite(x)):
        return None
    value = float(d @ x)
    support = np.flatnonzero(lam > 1e-9 * max(1.0, float(lam.max())))
    if len(support) == 0:
        return value, None, None
    AS = A[support]
    if len(support) == A.shape[1]:  # a vertex: one square solve
        try:
            sol = np.linalg.solve(AS.T, d)
        except np.linalg.LinAlgError:
            sol, *_ = np.linalg.lstsq(AS.T, d, rcond=None)
    else:
        sol, *_ = np.linalg.lstsq(AS.T, d, rcond=None)
    if not np.all(sol >= 0.0):
        return value, None, None
    return value, float(sol @ b[support]), np.abs(sol @ AS - d)


def _bounds(found: list, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``λ_S·b_S + |r|·radius`` per :func:`_dual_bound` answer (``+inf`` without a
    certificate) and which are finite."""
    bounds = np.array([np.inf if f is None or f[1] is None else f[1] + f[2] @ radius
                       for f in found])
    return bounds, np.isfinite(bounds)


def support_bounds(A: np.ndarray, b: np.ndarray, directions: np.ndarray, radius: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Certified upper bounds on ``max {d_k·x : A x ≤ b, |x| ≤ radius}`` by weak duality.

    For each ``d_k``, DAQP's LP gives the active rows ``S``; ``λ_S`` solves ``λ_S A_S = d_k`` by
    least squares and, when ``λ_S ≥ 0``, ``d_k·x = λ_S A_S x − r·x ≤ λ_S·b_S + |r|·radius`` for
    every feasible ``x`` (``r = λ_S A_S − d_k``, the rounding residual): a bound that does not
    depend on the solver's accuracy, only on ``radius`` bounding the coordinates (``(n,)``).
    Returns the bounds ``(k,)`` and which are certified ``(k,)`` (elsewhere ``+inf``)."""
    solve, A, b, D = _lp_solver(A, b, directions)
    return _bounds([_dual_bound(solve, A, b, d) for d in D], radius)


def box_bounds(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Certified upper bounds on ``max x_j`` then ``max −x_j`` over the bounded
    ``{A x ≤ b}`` (``(2n,)``, ``A`` ``(m, n)``): :func:`support_bounds` with the rounding
    residual bounded on twice DAQP's own box plus one, one DAQP solve per direction. ``ok``
    ``(2n,)``; all ``False`` when a DAQP solve fails (no box to bound the residual on)."""
    n = np.shape(A)[1]
    solve, A, b, D = _lp_solver(A, b, np.vstack([np.eye(n), -np.eye(n)]))
    found = [_dual_bound(solve, A, b, d) for d in D]
    if any(f is None for f in found):
        return np.full(2 * n, np.inf), np.zeros(2 * n, dtype=bool)
    values = np.array([f[0] for f in found])
    radius = 2.0 * np.maximum(np.abs(values[:n]), np.abs(values[n:])) + 1.0
    return _bounds(found, radius)
