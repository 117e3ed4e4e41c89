"""Sound approximations of polytopes with a size knob (DESIGN.md §3.1: feasible sets *inner*).

Exact robust pre-images of coupled dynamics grow without bound: every pre-image adds the
ridge facets of a Minkowski sum with the zonotope ``−B U`` and the inverse map turns them, so
on a chain of two masses the exact members reach ~1,500 facets after six steps and cdd's vertex
enumeration takes seconds each. :func:`inner_reduce` caps the number of rows.

``inner_reduce(P, k)`` — direction **inner** (``Q ⊆ P``), at most ``k + 2n`` rows:

1. ``c``: the Chebyshev centre of ``P``; ``Q₀``: the bounding box of ``P`` (``2n`` rows,
   ``Q₀ ⊇ P``).
2. Greedy template: rows of ``P`` are added to ``Q₀`` in rounds, each round the ones that
   ``Q₀`` violates most, relative to their distance from ``c``:
   ``(h_{Q₀}(p_j) − q_j) / (q_j − p_j·c)``; ``Q₀ ⊇ P`` throughout (its rows are valid for ``P``).
3. The largest homothet of ``Q₀`` in ``P``: ``Q = y + λ Q₀`` with ``(y, λ)`` from one LP,
   ``max λ  s.t.  p_j·y + λ h_{Q₀}(p_j) ≤ q_j`` for every row ``p_j·x ≤ q_j`` of ``P``
   (``0 ≤ λ ≤ 1``). Since ``h_Q(p_j) = p_j·y + λ h_{Q₀}(p_j)``, this is exactly ``Q ⊆ P`` —
   up to the accuracy of the support values ``h_{Q₀}`` (vertices of ``Q₀`` by cdd up to
   4-D, LPs above), against which a relative margin of ``1e-7`` is kept. The shrink
   about the Chebyshev centre ``c``, ``c + λ(Q₀ − c) = (1 − λ)c + λQ₀``, is a feasible point
   of this LP, so the homothet is never smaller; it is the fallback when the LP fails.

Measured on the coupled chain (``scripts/bench.py --section scaling``, n = 4, ``k = 32``): the
greedy template needs about four rounds — with two, the pre-images shrink to nothing within a
few steps (4 polytopes, ``x₀`` outside the sets); with four or more the sets keep ``x₀`` and
the closed loop satisfies the task. Its cost is one vertex enumeration of ``Q₀`` per round.

The knob ``k`` trades size for the loss ``1 − λ`` (reported in :class:`Reduction`). The test
``tests/geometry/test_approx.py`` samples points of ``Q`` and checks them in ``P``
(inner), and catches an outer result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.geometry import ops
from stmpc.geometry.lp import maximize_many, solve_lp
from stmpc.geometry.polytope import HPolytope

#: Up to this dimension the template's support values come from its vertices (cdd); above,
#: from LPs (a 6-D template of ~100 rows has too many vertices to enumerate).
VERTEX_SUPPORT_DIM = 4

#: Relative safety margin on the shrink factor (support values from LPs or cdd are rounded).
MARGIN = 1e-7


@dataclass(frozen=True, eq=False)
class Reduction:
    """The result of :func:`inner_reduce`: the polytope and the shrink factor ``λ ∈ [0, 1]``
    (``1``: no reduction was needed or nothing was lost)."""

    polytope: HPolytope
    shrink: float


def _support(Q: HPolytope, D: np.ndarray) -> np.ndarray:
    """``h_Q`` on the rows of ``D`` (vertices of ``Q`` in low dimension, else LPs)."""
    if Q.dim <= VERTEX_SUPPORT_DIM:
        try:
            V = ops.vertices(Q)
            return (V @ D.T).max(axis=0)
        except Exception:  # noqa: BLE001 - any cdd trouble: the LP route below
            pass
    values, statuses = maximize_many(Q.A, Q.b, D)
    bad = np.array([s != "optimal" for s in statuses])
    values[bad] = np.inf  # unknown: read as sticking out (λ gets smaller, still inner)
    return values


def inner_reduce(P: HPolytope, max_rows: int, rounds: int = 4) -> Reduction:
    """An inner approximation ``Q ⊆ P`` with at most ``max_rows + 2n`` rows (module docstring).

    ``P`` must be bounded and full-dimensional; a ``P`` with at most ``max_rows`` rows is
    returned unchanged (``shrink = 1``). An empty or flat ``P`` gives the empty set.
    """
    n = P.dim
    A, b, empty = ops.unit_rows(P)
    if empty:
        return Reduction(HPolytope.empty(n), 0.0)
    if A.shape[0] <= max_rows:
        return Reduction(P, 1.0)
    c, r = ops.chebyshev_ball(HPolytope(A, b))
    if not np.isfinite(r) or r <= 0.0:
        return Reduction(HPolytope.empty(n), 0.0)
    depth = b - A @ c  # > 0
    lower, upper = ops.bounding_box(P if P.vertices is not None else HPolytope(A, b))
    eye = np.eye(n)
    TA, Tb = np.vstack([eye, -eye]), np.concatenate([upper, -lower])
    chosen = np.zeros(A.shape[0], dtype=bool)
    h = _support(HPolytope(TA, Tb), A)
    per_round = max(1, max_rows // rounds)
    for _ in range(rounds):
        excess = (h - b) / depth
        excess[chosen] = -np.inf
        order = np.argsort(-excess)
        add = [j for j in order[:min(per_round, max_rows - int(chosen.sum()))]
               if excess[j] > 1e-3]
        if not add:
            break
        chosen[add] = True
        TA, Tb = np.vstack([TA, A[add]]), np.concatenate([Tb, b[add]])
        h = _support(HPolytope(TA, Tb), A)
    return _largest_homothet(A, b, TA, Tb, h, c)


def _largest_homothet(A: np.ndarray, b: np.ndarray, TA: np.ndarray, Tb: np.ndarray,
                      h: np.ndarray, c: np.ndarray) -> Reduction:
    """The largest ``y + λ Q₀ ⊆ P`` (``Q₀ = {TA x ≤ Tb}``, ``P = {A x ≤ b}``, ``h = h_{Q₀}(A)``).

    ``h_{y + λQ₀}(a_j) = a_j·y + λ h_j``, so ``y + λ Q₀ ⊆ P`` iff ``a_j·y + λ h_j ≤ b_j`` for
    every row: one LP in ``(y, λ)``, maximising ``λ ≤ 1`` with a margin of ``MARGIN·(1 + |b_j|)``.
    If the LP fails, the shrink about ``c`` (an interior point of ``P``) is used instead.
    """
    n = A.shape[1]
    finite = np.isfinite(h)
    if finite.all():
        cost = np.zeros(n + 1)
        cost[-1] = -1.0
        G = np.hstack([A, h[:, None]])
        res = solve_lp(cost, G, b - MARGIN * (1.0 + np.abs(b)),
                       bounds=[(None, None)] * n + [(0.0, 1.0)])
        if res.ok and res.x[-1] > 0.0:
            y, lam = res.x[:n], float(res.x[-1])
            return Reduction(HPolytope(TA, lam * Tb + TA @ y), lam)
    depth = b - A @ c
    reach = h - A @ c
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = np.where(reach > depth, depth / reach, 1.0)
    lam = float(min(1.0, ratios.min())) * (1.0 - MARGIN)
    return Reduction(HPolytope(TA, TA @ c + lam * (Tb - TA @ c)), lam)
