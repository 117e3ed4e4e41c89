"""Property tests: Minkowski sums and robust pre-images equal the exact-rational reference.

The reference takes the exact vertices of every operand (:mod:`stmpc.geometry.exact`):
``P ⊕ Q = conv{p + q}`` over vertex pairs, and ``RPre(S) ∩ X`` as the projection of the exact
vertices of ``{(x, u) : A x + B u ∈ S ⊖ W, u ∈ U, x ∈ X}`` (``S ⊖ W`` by the support values of
``W``'s exact vertices). Each result is compared both ways: the reference's points lie in the
result (outer), and the result's exact vertices lie in the reference's hull (inner).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from property_families import ALL, FULL, exact_vertices, outside, support_gap

from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope


def _tol(*arrays: np.ndarray) -> float:
    return 1e-8 * max([1.0] + [float(np.abs(X).max(initial=0.0)) for X in arrays])


def disturbance(kind: str, rng: np.random.Generator, n: int) -> HPolytope:
    """Small operands: an octahedron (cross-polytope), a random zonotope, a box, a simplex."""
    r = 0.05
    if kind == "octahedron":
        S = np.array(list(itertools.product([-1.0, 1.0], repeat=n)))
        return HPolytope(S, np.full(len(S), r))
    if kind == "zonotope":
        G = r * rng.normal(size=(n + 1, n))
        corners = np.array(list(itertools.product([-1.0, 1.0], repeat=n + 1))) @ G
        return ops.from_vertices(corners)
    if kind == "box":
        return HPolytope.box(-r * rng.uniform(0.2, 1, n), r * rng.uniform(0.2, 1, n))
    simplex = np.vstack([-np.ones(n), np.eye(n)]) * r
    return HPolytope(ops.from_vertices(simplex).A, ops.from_vertices(simplex).b)


KINDS = ["octahedron", "zonotope", "box", "simplex"]


def check_sum(name: str, kind: str, n: int, seed: int) -> None:
    rng = np.random.default_rng(3000 * n + seed)
    P, _, _ = ALL[name](rng, n)
    Q = disturbance(kind, rng, n)
    S = ops.minkowski_sum(HPolytope(P.A, P.b), Q)
    sums = (exact_vertices(P)[:, None, :] + exact_vertices(Q)[None]).reshape(-1, n)
    tol = _tol(sums)
    assert outside(S.A, S.b, sums) <= tol  # every p + q in the result
    assert support_gap(exact_vertices(S), S.A, S.b, sums) <= tol  # nothing more
    if S.vertices is not None:
        assert support_gap(S.vertices, S.A, S.b, sums) <= tol
        assert outside(S.A, S.b, S.vertices) <= tol


def _system(rng: np.random.Generator, n: int, singular: bool):
    A = rng.normal(size=(n, n))
    A /= max(1.0, float(np.abs(np.linalg.eigvals(A)).max()))
    if singular:
        A[:, 0] = A[:, 1]
    m = int(rng.integers(1, 3))
    return A, rng.normal(size=(n, m)), m


def check_preimage(name: str, kind: str, n: int, seed: int, singular: bool) -> None:
    rng = np.random.default_rng(4000 * n + seed + (500 if singular else 0))
    S, c, _ = FULL[name](rng, n)
    W = disturbance(kind, rng, n)
    A, B, m = _system(rng, n, singular)
    U = HPolytope.box(-np.ones(m), np.ones(m)) if seed % 2 == 0 else \
        ops.from_vertices(np.vstack([np.eye(m), -np.eye(m)]) * 1.5 + 0.1)  # a non-box U
    X = HPolytope.box(c - 4, c + 4)
    pre = ops.preimage_robust(HPolytope(S.A, S.b), A, B, U, W)
    # reference: exact vertices of the lifted set (x, u), projected onto x
    AS, bS, _ = ops.unit_rows(S)
    hW = (exact_vertices(W) @ AS.T).max(axis=0)
    lifted = HPolytope(
        np.vstack([np.hstack([AS @ A, AS @ B]), np.hstack([np.zeros((U.n_constraints, n)), U.A]),
                   np.hstack([X.A, np.zeros((X.n_constraints, m))])]),
        np.concatenate([bS - hW, U.b, X.b]))
    ref = exact_vertices(lifted)[:, :n]
    clipped = ops.intersection(pre, X)
    got = exact_vertices(clipped)
    if len(ref) == 0:
        assert len(got) == 0
        return
    tol = _tol(ref)
    assert support_gap(got, clipped.A, clipped.b, ref) <= tol  # inner: nothing the ref lacks
    assert outside(clipped.A, clipped.b, ref) <= tol  # and exact: nothing lost


SUM_CASES = [pytest.param(f, k, n, s, id=f"{f}-{k}-{n}d-{s}") for f in ALL for k in KINDS
             for n in (2, 3) for s in (0,) if not (f == "many_rows" and k == "zonotope")]


@pytest.mark.parametrize(("name", "kind", "n", "seed"), SUM_CASES)
def test_minkowski_sum_matches_the_exact_reference(name, kind, n, seed):
    check_sum(name, kind, n, seed)


@pytest.mark.parametrize("singular", [False, True])
@pytest.mark.parametrize(("name", "kind", "n", "seed"), [
    pytest.param(f, k, n, s, id=f"{f}-{k}-{n}d-{s}") for f in ("plain", "near_parallel",
                                                             "duplicated_zero")
    for k in ("octahedron", "box") for n in (2, 3) for s in (0, 1)])
def test_robust_preimage_matches_the_exact_reference(name, kind, n, seed, singular):
    check_preimage(name, kind, n, seed, singular)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "kind", "n", "seed"), [
    pytest.param(f, k, n, s, id=f"{f}-{k}-{n}d-{s}") for f in ALL for k in KINDS
    for n in (2, 3, 4) for s in range(1, 3)
    if not (f == "many_rows" and n > 3) and not (k in ("octahedron", "zonotope") and n > 4)])
def test_minkowski_sum_matches_the_exact_reference_many(name, kind, n, seed):
    check_sum(name, kind, n, seed)


@pytest.mark.slow
@pytest.mark.parametrize("singular", [False, True])
@pytest.mark.parametrize(("name", "kind", "n", "seed"), [
    pytest.param(f, k, n, s, id=f"{f}-{k}-{n}d-{s}") for f in FULL
    for k in KINDS for n in (2, 3, 4) for s in range(2, 4) if not (f == "many_rows" and n > 2)])
def test_robust_preimage_matches_the_exact_reference_many(name, kind, n, seed, singular):
    check_preimage(name, kind, n, seed, singular)


def test_edges_of_only_ill_conditioned_simple_vertices():
    """The graph check of an H-to-V answer whose simple vertices all have nearly parallel tight
    rows (none well-conditioned enough to follow) crashed on an empty boolean index."""
    check_preimage("near_parallel", "zonotope", 4, 3, False)
