"""Test-only families of random polytopes for the geometry property tests.

Each family is a function ``(rng, n) -> (P, centre, half)`` with ``P ⊆ centre + [−half, half]ⁿ``
bounded and ``centre`` inside ``P`` (for the flat family: inside its relative interior):

* ``plain`` — random unit normals plus a box (``geometry_oracle.random_polytope``);
* ``near_parallel`` — every other row repeated with its normal turned by ~1e-7 and its offset
  moved by ~1e-9 (the input on which floating-point double description loses vertices);
* ``duplicated_zero`` — rows repeated exactly, scaled by 10³ and 10⁻³, and zero rows
  ``0·x ≤ 1`` mixed in;
* ``many_rows`` — 100–160 random tangent planes of a ball (most of them facets) plus a box;
* ``flat`` — a plain polytope squashed onto a hyperplane through its centre by two opposite
  rows with equal offsets (no interior).

Exact references come from :mod:`stmpc.geometry.exact` on the float input as given.
"""

from __future__ import annotations

import numpy as np
from geometry_oracle import random_polytope

from stmpc.geometry import exact, ops
from stmpc.geometry.polytope import HPolytope


def plain(rng: np.random.Generator, n: int):
    return random_polytope(rng, n)


def near_parallel(rng: np.random.Generator, n: int):
    P, c, h = random_polytope(rng, n, m=2 * n + 2)
    A, b = P.A[::2], P.b[::2]
    turned = A + 1e-7 * rng.normal(size=A.shape)
    turned /= np.linalg.norm(turned, axis=1, keepdims=True)
    A2 = np.vstack([P.A, turned])
    b2 = np.concatenate([P.b, b + turned @ c - A @ c + 1e-9 * rng.uniform(-1, 1, len(b))])
    return HPolytope(A2, b2), c, h


def duplicated_zero(rng: np.random.Generator, n: int):
    P, c, h = random_polytope(rng, n, m=n + 3)
    k = P.n_constraints
    pick = rng.choice(k, size=max(2, k // 3), replace=False)
    A = np.vstack([P.A, P.A[pick], 1e3 * P.A[pick], 1e-3 * P.A[pick], np.zeros((2, n))])
    b = np.concatenate([P.b, P.b[pick], 1e3 * P.b[pick], 1e-3 * P.b[pick], [1.0, 0.0]])
    order = rng.permutation(len(b))
    return HPolytope(A[order], b[order]), c, h


def many_rows(rng: np.random.Generator, n: int):
    m = int(rng.integers(100, 161))
    c = rng.uniform(-2, 2, size=n)
    N = rng.normal(size=(m, n))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    half = 1.2
    eye = np.eye(n)
    A = np.vstack([N, eye, -eye])
    b = np.concatenate([1.0 + N @ c, c + half, half - c])
    return HPolytope(A, b), c, half


def flat(rng: np.random.Generator, n: int):
    P, c, h = random_polytope(rng, n)
    a = rng.normal(size=n)
    a /= np.linalg.norm(a)
    return HPolytope(np.vstack([P.A, a, -a]), np.concatenate([P.b, [a @ c, -(a @ c)]])), c, h


FULL = {"plain": plain, "near_parallel": near_parallel, "duplicated_zero": duplicated_zero,
        "many_rows": many_rows}
ALL = {**FULL, "flat": flat}


def exact_vertices(P: HPolytope) -> np.ndarray:
    """The vertices of the bounded ``P`` in rational arithmetic (rounded at the end)."""
    A, b, empty = ops.unit_rows(P)
    if empty:
        return np.zeros((0, P.dim))
    pts, rays, lines = exact.h_to_v(A, b)
    assert len(rays) == 0 and len(lines) == 0, "a family produced an unbounded set"
    return pts


def outside(A: np.ndarray, b: np.ndarray, X: np.ndarray) -> float:
    """Largest distance by which a point of ``X`` violates a (normalised) row of ``A x ≤ b``."""
    A, b, empty = ops.unit_rows(HPolytope(A, b))
    if len(X) == 0:
        return -np.inf
    if empty:
        return np.inf
    if len(A) == 0:
        return -np.inf
    return float((X @ A.T - b).max())


def support_gap(V: np.ndarray, A: np.ndarray, b: np.ndarray, Y: np.ndarray,
                rng: np.random.Generator | None = None) -> float:
    """How far ``conv(V)`` reaches beyond ``conv(Y)``, where ``V`` are the vertices of
    ``{A x ≤ b}``: ``max_d h_V(d) − h_Y(d)`` over one direction inside the normal cone of each
    vertex (the mean of its tight unit rows: a vertex outside ``conv(Y)`` shows there) and 64
    random directions. No hull of ``Y`` is built (in 6-D Qhull gives 10⁵ facets)."""
    if len(V) == 0:
        return -np.inf
    if len(Y) == 0:
        return np.inf
    Au, bu, _ = ops.unit_rows(HPolytope(A, b))
    scale = 1e-9 * max(1.0, float(np.abs(V).max()))
    tight = np.abs(V @ Au.T - bu) <= 1e3 * scale
    D = (tight.astype(float) @ Au)
    norms = np.linalg.norm(D, axis=1)
    D = D[norms > 1e-12] / norms[norms > 1e-12, None]
    rng = np.random.default_rng(0) if rng is None else rng
    R = rng.normal(size=(64, V.shape[1]))
    D = np.vstack([D, R / np.linalg.norm(R, axis=1, keepdims=True)])
    return float(((V @ D.T).max(axis=0) - (Y @ D.T).max(axis=0)).max())
