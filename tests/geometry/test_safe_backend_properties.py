"""Property tests: no exception escapes the safe backend, and its step stays an outer approximation.

Random pieces of every family (flat, duplicated and zero rows, nearly parallel, 100+ rows),
plus unbounded and empty ones and pieces with a wrong vertex cache, go through every operation
of :class:`~stmpc.reach.safe_backend.SafeBackend` over the Python backend, with random
dynamics (invertible and singular ``A``) and polytopic ``W`` (octahedron, box). Nothing may
raise; every step must contain the images of sampled points of the piece plus ``W``'s vertices;
the cover test must never accept a piece with a sampled point outside every member.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from property_families import ALL

from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.python_backend import PythonBackend
from stmpc.reach.safe_backend import SafeBackend


def _pieces(rng: np.random.Generator, n: int) -> list[tuple[str, HPolytope, np.ndarray]]:
    """``(label, piece, sample points of it)``; samples are empty for unbounded/empty pieces."""
    out = []
    for name, family in ALL.items():
        if name == "many_rows" and n > 3:
            continue
        P, _, _ = family(rng, n)
        V = ops.vertices(P)
        X = np.vstack([V, rng.dirichlet(np.ones(len(V)), size=50) @ V])
        out.append((name, P, X))
    P, _, _ = ALL["plain"](rng, n)
    slab = HPolytope(np.vstack([np.eye(n)[:1], -np.eye(n)[:1]]), np.ones(2))
    out.append(("unbounded", slab, np.zeros((0, n))))
    out.append(("empty", HPolytope(np.vstack([P.A, P.A[:1] * -1]),
                                   np.append(P.b, -P.b[0] - 1.0)), np.zeros((0, n))))
    bad_cache = HPolytope(P.A, P.b, vertices=np.zeros((1, n)) + 100.0)
    out.append(("wrong_cache", bad_cache, np.zeros((0, n))))
    return out


def _disturbance(kind: str, n: int) -> HPolytope:
    if kind == "octahedron":
        S = np.array(list(itertools.product([-1.0, 1.0], repeat=n)))
        return HPolytope(S, np.full(len(S), 0.02))
    return HPolytope.box(-0.02 * np.ones(n), 0.02 * np.ones(n))


def check_safe(n: int, seed: int, kind: str, singular: bool) -> None:
    rng = np.random.default_rng(6000 * n + seed)
    A = rng.normal(size=(n, n))
    A /= max(1.0, float(np.abs(np.linalg.eigvals(A)).max()))
    if singular:
        A[:, 0] = 0.0
    B = rng.normal(size=(n, 1))
    W = _disturbance(kind, n)
    safe = SafeBackend(PythonBackend(A, B, W), A, B, W)
    u = rng.uniform(-1, 1, size=1)
    WV = ops.vertices(W)
    box = HPolytope.box(-3 * np.ones(n), 3 * np.ones(n))
    for _, P, X in _pieces(rng, n):
        image = safe.step(P, u)
        if len(X):
            reach = ((X @ A.T + B @ u)[:, None, :] + WV[None]).reshape(-1, n)
            assert np.all(ops.contains_point(image, reach, tol=1e-7))
        cells = [HPolytope(np.eye(n)[:1], np.zeros(1)), HPolytope(-np.eye(n)[:1], np.zeros(1))]
        parts = safe.split(P, cells)
        if len(X):  # every sampled point stays in a kept part
            kept = [q for q in parts if q is not None]
            inside = np.zeros(len(X), dtype=bool)
            for q in kept:
                inside |= ops.contains_point(q, X, tol=1e-7)
            flat = ops.chebyshev_ball(P)[1] <= 1e-9
            assert inside.all() or flat
        safe.has_interior(P)
        safe.is_empty(P)
        covered = safe.is_covered(P, [box, HPolytope.box(np.zeros(n), 9 * np.ones(n))])
        if covered and len(X):
            out_box = (np.abs(X) > 3 + 1e-6).any(axis=1)
            out_pos = (X < -1e-6).any(axis=1) | (X > 9 + 1e-6).any(axis=1)
            assert not np.any(out_box & out_pos)
        safe.contains(P, X[0] if len(X) else np.zeros(n))
        safe.intersection(P, box)
    for fault in safe.drain_faults():
        assert ";" in fault  # each fault names the operation and the reading taken


CASES = [pytest.param(n, s, k, sing, id=f"{n}d-{s}-{k}-{'singular' if sing else 'regular'}")
         for n in (2, 3) for s in (0,) for k in ("octahedron", "box") for sing in (False, True)]


@pytest.mark.parametrize(("n", "seed", "kind", "singular"), CASES)
def test_no_exception_escapes_the_safe_backend(n, seed, kind, singular):
    check_safe(n, seed, kind, singular)


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed", "kind", "singular"), [
    pytest.param(n, s, k, sing, id=f"{n}d-{s}-{k}-{'singular' if sing else 'regular'}")
    for n in (2, 3, 4) for s in range(1, 3) for k in ("octahedron", "box")
    for sing in (False, True)])
def test_no_exception_escapes_the_safe_backend_many(n, seed, kind, singular):
    check_safe(n, seed, kind, singular)
