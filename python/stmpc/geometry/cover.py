"""Region algebra on finite unions of H-polytopes: difference and exact cover (DESIGN.md §3.1).

A belief piece ``P`` is safe when it lies in the union ``𝔛 = ∪_j Q_j`` of feasible-set members;
testing it against one member at a time is sound but loses trigger length, so the test here is
exact: ``P`` is split by the facets of one member at a time and the remainders are tested
against the others (region difference).

"Up to measure zero": pieces are closed and share boundaries, and a remainder is discarded only
when it is thinner than ``tol`` (a distance) across the facet that cut it; a ``P`` of lower
dimension is treated inside its own affine hull (a point is covered iff some member contains it;
a segment iff the members cover it as a segment). So ``is_covered`` may answer ``True`` when
``P`` pokes out of the union by at most ``tol``, and never otherwise; ``False`` is always a
proof that a ball of ``P`` (of its own dimension) lies outside every member.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stmpc.geometry.ops import (
    TOL,
    VERTEX_DIM,
    affine_frame,
    chebyshev_ball,
    clip,
    contains_point,
    intersection,
    remove_redundancy,
    spans_space,
    unit_rows,
    vertices,
)
from stmpc.geometry.polytope import HPolytope


class _Member:
    """A union member prepared once per query: unit rows and (in low dimension) vertices."""

    __slots__ = ("A", "b", "empty", "whole", "V", "poly")

    def __init__(self, Q: HPolytope, tol: float, want_vertices: bool):
        self.poly = Q
        self.A, self.b, self.empty = unit_rows(Q, tol)
        self.whole = not self.empty and self.A.shape[0] == 0
        self.V = Q.vertices
        if self.V is None and want_vertices and not (self.empty or self.whole):
            try:
                self.V = vertices(Q, tol)
            except ValueError:  # unbounded member: no vertex shortcut
                self.V = None
        if self.V is not None and len(self.V) == 0:
            self.empty = True

    def slack(self, X: np.ndarray) -> np.ndarray:
        """``A x − b`` for the points ``X`` ``(k, n)``: shape ``(k, m)``."""
        return X @ self.A.T - self.b

    def contains(self, X: np.ndarray, tol: float) -> np.ndarray:
        """Which points of ``X`` lie in the member (up to ``tol``)."""
        if self.empty:
            return np.zeros(len(X), dtype=bool)
        if self.whole:
            return np.ones(len(X), dtype=bool)
        return np.all(self.slack(X) <= tol, axis=1)


def _with_vertices(R: HPolytope, tol: float) -> HPolytope:
    """``R`` with its vertices (guard: a clip whose redundancy removal came back without them,
    as it did when cdd reported spurious rays, would otherwise fail here with a TypeError)."""
    return R if R.vertices is not None else HPolytope(R.A, R.b, vertices=vertices(R, tol))


def _overlaps(R: HPolytope, VR: np.ndarray, Q: _Member, S: np.ndarray, tol: float) -> bool:
    """Whether ``R ∩ Q`` may have interior (False is a proof that it has none).

    Separating facets of ``Q`` (from the slacks ``S`` of ``R``'s vertices) and of ``R`` (from
    ``Q``'s vertices) are checked first; in the plane that test is complete, elsewhere an
    inconclusive test is settled by the Chebyshev radius of ``R ∩ Q``.
    """
    if np.any(S.min(axis=0) >= -tol):
        return False
    if Q.V is not None:
        Ar, br, _ = unit_rows(R, tol)
        if np.any((Q.V @ Ar.T - br).min(axis=0) >= -tol):
            return False
        if R.dim <= 2:
            return True
    return chebyshev_ball(intersection(R, Q.poly), tol)[1] > tol


def _subtract(R: HPolytope, Q: _Member, tol: float) -> list[HPolytope]:
    """Full-dimensional pieces covering ``closure(R \\ Q)``; ``R`` full-dimensional with vertices.

    Rows ``q_i·x ≤ h_i`` of ``Q`` that cut ``R`` are taken one at a time:
    ``R ∩ {q_1 ≥ h_1}``, ``R ∩ {q_1 ≤ h_1, q_2 ≥ h_2}``, … A piece is kept when it is thicker
    than ``tol`` along ``q_i`` and its vertices spread by more than ``tol`` in every direction
    (a flat piece, measure zero, can have many vertices: the earlier clips may have flattened
    it along another direction); the running remainder stops as soon as it loses its interior
    in the same sense.
    """
    VR = R.vertices
    if Q.empty:
        return [R]
    if Q.whole:
        return []
    S = Q.slack(VR)
    smax = S.max(axis=0)
    if np.all(smax <= tol):
        return []
    if not _overlaps(R, VR, Q, S, tol):
        return [R]
    cutting = np.flatnonzero(smax > tol)
    pieces: list[HPolytope] = []
    cur = R
    for step, i in enumerate(cutting):
        q, h = Q.A[i], Q.b[i]
        s = cur.vertices @ q - h
        if s.max() > tol:
            piece = _with_vertices(clip(cur, -q, -h, tol), tol)
            if spans_space(piece.vertices, R.dim, tol):
                pieces.append(piece)
        if s.min() >= -tol:  # nothing of the remainder is left below this facet
            return pieces
        if step + 1 < len(cutting):
            cur = _with_vertices(clip(cur, q, h, tol), tol)
            if not spans_space(cur.vertices, R.dim, tol):  # no interior left
                return pieces
    return pieces


def _prepare(P: HPolytope, union: Sequence[HPolytope], tol: float):
    """``(P', members', point)`` with ``P'`` full-dimensional in its affine hull.

    Returns ``P' = None`` when ``P`` is empty; ``point`` is set (and ``P' = None``) when ``P``
    is a single point. Members are re-expressed in the coordinates of ``aff(P)``.
    """
    V = vertices(P, tol)
    n = P.dim
    if len(V) == 0:
        return None, [], None
    x0, N = affine_frame(V, tol)
    d = N.shape[1]
    if d == 0:
        return None, list(union), x0
    if d == n:
        full = P if P.vertices is not None else HPolytope(P.A, P.b, vertices=V)
        return full, list(union), None
    local = HPolytope(P.A @ N, P.b - P.A @ x0, vertices=(V - x0) @ N)
    members = [HPolytope(Q.A @ N, Q.b - Q.A @ x0) for Q in union]
    return local, members, None


def _remainders(P: HPolytope, members: list[_Member], tol: float, stop_early: bool
                ) -> list[HPolytope] | bool:
    """Pieces of ``closure(P \\ ∪ members)``; with ``stop_early`` just whether it is empty."""
    V = P.vertices
    candidates = []
    for Q in members:
        if Q.empty:
            continue
        if Q.whole:
            return True if stop_early else []
        S = Q.slack(V)
        if np.all(S <= tol):
            return True if stop_early else []
        if np.any(S.min(axis=0) >= -tol):
            continue  # a facet of Q separates it from P
        candidates.append((int(np.sum(np.all(S <= tol, axis=1))), Q))
    if not candidates:
        return False if stop_early else [P]
    candidates.sort(key=lambda item: -item[0])
    order = [Q for _, Q in candidates]
    if stop_early:
        probes = np.vstack([V.mean(axis=0), V])
        covered = np.zeros(len(probes), dtype=bool)
        for Q in order:
            covered |= Q.contains(probes, tol)
        if not covered.all():
            return False
    pieces = [P]
    for j, Q in enumerate(order):
        pieces = [piece for R in pieces for piece in _subtract(R, Q, tol)]
        if not pieces:
            return True if stop_early else []
        if stop_early:
            rest = order[j + 1:]
            centres = np.array([R.vertices.mean(axis=0) for R in pieces])
            hit = np.zeros(len(centres), dtype=bool)
            for Q2 in rest:
                hit |= Q2.contains(centres, tol)
            if not hit.all():
                return False
    return False if stop_early else pieces


def is_covered(P: HPolytope, union: Sequence[HPolytope], tol: float = TOL) -> bool:
    """Exact cover test ``P ⊆ ∪_j Q_j`` up to measure zero (see the module docstring).

    ``P`` must be bounded. Members are pruned when a facet separates them from ``P``; the test
    accepts at once when ``P`` lies in one member, rejects at once when the vertex centroid or a
    vertex of ``P`` lies in no member, and otherwise subtracts the members one at a time
    (those covering more vertices of ``P`` first), rejecting as soon as a remainder's centroid
    lies in none of the members still to come. Members with cached vertices
    (``ops.with_vertices``) are cheaper to test against. On
    :class:`~stmpc.errors.SolverError` a safety check must read "not covered".
    """
    local, members, point = _prepare(P, union, tol)
    if point is not None:
        return any(contains_point(Q, point, tol) for Q in members)
    if local is None:
        return True
    want = local.dim <= VERTEX_DIM
    prepared = [_Member(Q, tol, want) for Q in members]
    return bool(_remainders(local, prepared, tol, stop_early=True))


def difference(P: HPolytope, Q: HPolytope, tol: float = TOL) -> list[HPolytope]:
    """``closure(P \\ Q)`` as full-dimensional pieces (vertices cached, no redundant rows).

    ``P`` is split by the facets of ``Q`` one at a time (``P ∩ {q_1·x ≥ h_1}``,
    ``P ∩ {q_1·x ≤ h_1, q_2·x ≥ h_2}``, …), keeping the pieces thicker than ``tol``; the pieces
    overlap only on boundaries. A ``P`` without interior gives ``[]``.
    """
    return union_difference(P, [Q], tol)


def union_difference(P: HPolytope, union: Sequence[HPolytope], tol: float = TOL
                     ) -> list[HPolytope]:
    """``closure(P \\ ∪_j Q_j)`` as full-dimensional pieces (see :func:`difference`)."""
    V = vertices(P, tol)
    n = P.dim
    if not spans_space(V, n, tol):
        return []
    full = remove_redundancy(P if P.vertices is not None else HPolytope(P.A, P.b, vertices=V),
                             tol)
    want = n <= VERTEX_DIM
    prepared = [_Member(Q, tol, want) for Q in union]
    result = _remainders(full, prepared, tol, stop_early=False)
    return list(result)  # type: ignore[arg-type]
