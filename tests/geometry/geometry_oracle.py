"""Test-only polytope generators and oracles that do not use :mod:`stmpc.geometry.ops`.

Random polytopes are built directly in H-form (random unit normals around a centre, plus a box
so that they are bounded); vertices and hulls come from Qhull (SciPy), an implementation
independent of cdd; points are sampled by rejection from the known box.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection

from stmpc.geometry.polytope import HPolytope


def random_polytope(rng: np.random.Generator, n: int, m: int | None = None,
                    scale: float = 1.0) -> tuple[HPolytope, np.ndarray, float]:
    """``(P, centre, half)``: ``P ⊆ centre + [−half, half]ⁿ`` contains a ball of radius ``scale``.

    ``m`` random unit normals at offsets in ``[1, 1.6]·scale`` from the centre, plus the box.
    """
    m = 3 * n + 2 if m is None else m
    centre = rng.uniform(-2, 2, size=n)
    N = rng.normal(size=(m, n))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    off = scale * rng.uniform(1.0, 1.6, size=m)
    half = 2.0 * scale
    eye = np.eye(n)
    A = np.vstack([N, eye, -eye])
    b = np.concatenate([off + N @ centre, centre + half, half - centre])
    return HPolytope(A, b), centre, half


def qhull_vertices(P: HPolytope, interior: np.ndarray) -> np.ndarray:
    """Vertices ``(k, n)`` of a full-dimensional ``P``; ``interior`` strictly inside (Qhull)."""
    if P.dim == 1:
        a, b = P.A[:, 0], P.b
        hi = np.min(b[a > 0] / a[a > 0])
        lo = np.max(b[a < 0] / a[a < 0])
        return np.array([[lo], [hi]])
    hs = HalfspaceIntersection(np.hstack([P.A, -P.b[:, None]]), interior)
    pts = hs.intersections
    keep = []
    for p in pts:  # Qhull reports a degenerate vertex once per facet simplex
        if not any(np.max(np.abs(p - q)) < 1e-8 for q in keep):
            keep.append(p)
    return np.array(keep)


def qhull_hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` of ``conv(points)`` for full-dimensional point sets (Qhull facets)."""
    if points.shape[1] == 1:
        return np.array([[1.0], [-1.0]]), np.array([points.max(), -points.min()])
    hull = ConvexHull(points)
    return hull.equations[:, :-1], -hull.equations[:, -1]


def sample_box(rng: np.random.Generator, centre: np.ndarray, half: float, k: int) -> np.ndarray:
    """``k`` uniform points of the box ``centre + [−half, half]ⁿ``; shape ``(k, n)``."""
    return centre + half * rng.uniform(-1, 1, size=(k, centre.size))


def sample_in(rng: np.random.Generator, P: HPolytope, centre: np.ndarray, half: float,
              k: int) -> np.ndarray:
    """Up to ``k`` uniform points of ``P`` by rejection from its bounding box."""
    draws = sample_box(rng, centre, half, 40 * k)
    inside = np.all(draws @ P.A.T <= P.b, axis=1)
    return draws[inside][:k]
