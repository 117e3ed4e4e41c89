"""Exact 2-D fast paths on polygons that carry their vertices (NumPy only, no LP, no cdd).

The drone (DESIGN.md §4) and every planar case spend their time on two operations: clipping a
polygon by a half-plane (region difference, belief splitting) and adding a box to a polygon
(belief prediction). Both have exact closed forms in the plane; these are ~5× faster than a
vertex enumeration. Inputs are full-dimensional convex polygons given by unit rows ``(A, b)``
and their vertex set ``V`` ``(k, 2)`` (any order). Results come back as redundancy-free unit
rows and the vertex set.
"""

from __future__ import annotations

import numpy as np


def ordered(V: np.ndarray) -> np.ndarray:
    """The vertices of a convex polygon in counter-clockwise order (by angle about the mean)."""
    c = V.mean(axis=0)
    return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]


def facets(V: np.ndarray, A: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """Rows of ``{A x ≤ b}`` (unit rows) tight at two or more of the distinct points ``V``."""
    active = np.abs(V @ A.T - b) <= tol
    return active.sum(axis=0) >= 2


def is_full(V: np.ndarray, tol: float) -> bool:
    """Whether the points ``V`` ``(k, 2)`` span the plane (some triangle wider than ``tol``)."""
    if len(V) < 3:
        return False
    D = V[1:] - V[0]
    cross = np.abs(D[:, None, 0] * D[None, :, 1] - D[:, None, 1] * D[None, :, 0])
    return bool(cross.max() > tol * max(1.0, float(np.abs(D).max())))


def dedupe_normals(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit rows with (numerically) equal normals merged into the tightest one (any dimension)."""
    if len(b) <= 1:
        return A, b
    # equal up to rounding only: merging normals 1e-6 apart moves the set by 1e-6 x its size
    same = np.abs(A[:, None, :] - A[None, :, :]).max(axis=2) <= 1e-14
    first = np.argmax(same, axis=1)
    keep = first == np.arange(len(b))
    tightest = np.where(same, b[None, :], np.inf).min(axis=1)
    return A[keep], tightest[keep]


def dedupe_points(V: np.ndarray, tol: float) -> np.ndarray:
    """``V`` without points closer than ``tol`` (∞-norm) to an earlier one (small sets)."""
    if len(V) <= 1:
        return V
    close = np.abs(V[:, None, :] - V[None, :, :]).max(axis=2) <= tol
    return V[np.argmax(close, axis=1) == np.arange(len(V))]


def clip(A: np.ndarray, b: np.ndarray, V: np.ndarray, a: np.ndarray, beta: float, tol: float
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``P ∩ {a·x ≤ β}`` for the polygon ``P = {A x ≤ b} = conv(V)``; ``‖a‖ = 1``.

    Returns ``(A', b', V')``: vertices kept where ``a·v ≤ β + tol``, plus the crossing points of
    the edges that go from ``a·v < β − tol`` to ``a·v > β + tol``; rows not tight along an edge
    of the result are dropped. ``V'`` may be empty or lower-dimensional (fewer than 3 points).
    """
    W = ordered(V)
    s = W @ a - beta
    keep = s <= tol
    if keep.all():
        return A, b, V
    nxt = np.roll(np.arange(len(W)), -1)
    s2 = s[nxt]
    cross = ((s < -tol) & (s2 > tol)) | ((s > tol) & (s2 < -tol))
    t = s[cross] / (s[cross] - s2[cross])
    new = W[cross] + t[:, None] * (W[nxt][cross] - W[cross])
    V2 = np.vstack([W[keep], new])
    A2 = np.vstack([A, a])
    b2 = np.append(b, beta)
    if len(V2) < 3:
        return A2, b2, V2
    f = facets(V2, A2, b2, tol)
    return A2[f], b2[f], V2


def minkowski(AP: np.ndarray, VP: np.ndarray, AQ: np.ndarray, VQ: np.ndarray, tol: float
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``P ⊕ Q`` of two full-dimensional polygons given by unit rows and vertices.

    Every edge of ``P ⊕ Q`` is parallel to an edge of ``P`` or of ``Q``, and each edge of a
    full-dimensional polygon is a row of any of its H-representations, so
    ``{x : a·x ≤ h_P(a) + h_Q(a)}`` over the rows ``a`` of both is exactly the sum; its vertices
    are the vertex sums tight at two of its edges.
    """
    N, _ = dedupe_normals(np.vstack([AP, AQ]), np.zeros(len(AP) + len(AQ)))
    h = (VP @ N.T).max(axis=0) + (VQ @ N.T).max(axis=0)
    sums = (VP[:, None, :] + VQ[None, :, :]).reshape(-1, 2)
    sums = sums[np.any(np.abs(sums @ N.T - h) <= tol, axis=1)]  # boundary points only
    sums = dedupe_points(sums, tol)
    active = np.abs(sums @ N.T - h) <= tol
    edge = active.sum(axis=0) >= 2
    corner = active[:, edge].sum(axis=1) >= 2
    return N[edge], h[edge], sums[corner]
