"""LP redundancy removal (DAQP's proposal certified by HiGHS, or Clarkson) and product (block)
structure, against independent oracles.

The LP route must keep exactly the facets Qhull finds (never drop a facet: that would enlarge the
set); the block routes must give the same set as the undivided computation.
"""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import qhull_hull, qhull_vertices, random_polytope

from stmpc.geometry import minrep, ops, product, redundancy
from stmpc.geometry.polytope import HPolytope


@pytest.fixture(params=["minrep", "clarkson"])
def method(request, monkeypatch):
    """Both ways of finding the rows to drop (:data:`redundancy.METHOD`)."""
    monkeypatch.setattr(redundancy, "METHOD", request.param)
    return request.param


def same_set(P: HPolytope, Q: HPolytope, tol: float = 1e-7) -> bool:
    return ops.is_subset(P, Q, tol) and ops.is_subset(Q, P, tol)


def _assert_qhull_facets(R: HPolytope, P: HPolytope, centre: np.ndarray) -> None:
    """Every Qhull facet of ``P`` is one row of ``R``, and every row of ``R`` is a facet."""
    Ah, bh = qhull_hull(qhull_vertices(P, centre))
    Ah, bh = Ah / np.linalg.norm(Ah, axis=1)[:, None], bh / np.linalg.norm(Ah, axis=1)
    for a, beta in zip(R.A, R.b, strict=True):
        assert np.any(np.all(np.abs(Ah - a) < 1e-6, axis=1) & (np.abs(bh - beta) < 1e-6))
    distinct = {tuple(np.round(np.r_[a, beta], 5)) for a, beta in zip(Ah, bh, strict=True)}
    assert R.n_constraints == len(distinct)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
@pytest.mark.parametrize("seed", range(4))
def test_lp_redundancy_keeps_exactly_the_qhull_facets(n, seed, method):
    rng = np.random.default_rng(seed)
    P, centre, _ = random_polytope(rng, n, m=4 * n)
    # redundant rows: shifted copies of random rows, and a far oblique row
    extra = P.A[:3]
    P = HPolytope(np.vstack([P.A, extra, np.ones(n)]),
                  np.concatenate([P.b, P.b[:3] + 0.5, [1e3]]))
    _assert_qhull_facets(ops.remove_redundancy(P, method="lp"), P, centre)


@pytest.mark.parametrize("n", [3, 5])
@pytest.mark.parametrize("seed", range(3))
def test_lp_redundancy_with_axis_rows_keeps_exactly_the_qhull_facets(n, seed, method):
    """A box (the state box of a feasible-set member) cut by random rows, with rows redundant
    for the box alone, rows redundant only for the cuts, and cuts just inside a box corner:
    the closed-form box pre-pass (:func:`redundancy.box_redundant`) and Clarkson together keep
    exactly Qhull's facets."""
    rng = np.random.default_rng(100 + seed)
    eye = np.eye(n)
    P, centre, _ = random_polytope(rng, n, m=3 * n)
    lower, upper = centre - 0.6, centre + 0.6  # a box that cuts P
    loose = rng.normal(size=(4, n))
    loose /= np.linalg.norm(loose, axis=1)[:, None]
    loose_b = loose @ centre + np.abs(loose) @ np.full(n, 0.6) + 0.3  # box-redundant
    corner = loose[:2]
    corner_b = corner @ centre + np.abs(corner) @ np.full(n, 0.6) - 1e-3  # cuts a corner
    Q = HPolytope(np.vstack([P.A, eye, -eye, loose, corner, P.A[:2]]),
                  np.concatenate([P.b, upper, -lower, loose_b, corner_b, P.b[:2] + 0.4]))
    A, b, _ = ops.unit_rows(Q)
    marked = redundancy.box_redundant(A, b)
    assert marked[len(P.b) + 2 * n:len(P.b) + 2 * n + 4].all()  # the loose rows
    assert not marked[len(P.b) + 2 * n + 4:len(P.b) + 2 * n + 6].any()  # the corner cuts
    _assert_qhull_facets(ops.remove_redundancy(Q, method="lp"), Q, centre)


@pytest.mark.parametrize("seed", range(3))
def test_a_wrong_redundancy_proposal_cannot_drop_a_facet(seed, monkeypatch):
    """DAQP only proposes: a proposal that marks facets as redundant (here every other row)
    is certified row by row by HiGHS, so the facets stay — and the proposal was wrong, so
    the certificate is what kept them."""
    n = 4
    rng = np.random.default_rng(200 + seed)
    P, centre, _ = random_polytope(rng, n, m=4 * n)
    P = HPolytope(np.vstack([P.A, P.A[:3]]), np.concatenate([P.b, P.b[:3] + 0.5]))
    facets = ops.remove_redundancy(P, method="lp")

    def every_other(A, b):
        return np.arange(len(b)) % 2 == 0

    monkeypatch.setattr(minrep, "proposed_redundant", every_other)
    A, b, _ = ops.unit_rows(P)
    proposed = every_other(A, b)
    is_facet = np.array([np.any(np.all(np.abs(facets.A - a) < 1e-9, axis=1)) for a in A])
    assert (proposed & is_facet).any()  # the proposal would drop facets
    _assert_qhull_facets(ops.remove_redundancy(P, method="lp"), P, centre)


def test_without_a_proposal_clarkson_decides(monkeypatch):
    rng = np.random.default_rng(9)
    P, centre, _ = random_polytope(rng, 5, m=20)
    P = HPolytope(np.vstack([P.A, P.A[:3]]), np.concatenate([P.b, P.b[:3] + 0.5]))
    calls = []
    monkeypatch.setattr(minrep, "proposed_redundant", lambda A, b: calls.append(1))
    _assert_qhull_facets(ops.remove_redundancy(P, method="lp"), P, centre)
    assert calls


def test_daqp_proposes_the_redundant_rows_of_a_box():
    A = np.vstack([np.eye(2), -np.eye(2), [[1.0, 1.0]], [[1.0, 1.0]]]) / np.array(
        [1, 1, 1, 1, np.sqrt(2), np.sqrt(2)])[:, None]
    b = np.array([1.0, 1.0, 1.0, 1.0, 5.0, 1.5 / np.sqrt(2)])
    assert minrep.proposed_redundant(A, b).tolist() == [False] * 4 + [True, False]
    assert minrep.proposed_redundant(A[:0], b[:0]) is None


def test_subset_skips_shared_rows_and_still_decides_exactly():
    """``is_subset`` skips the rows of ``outer`` that ``inner`` has itself; the answer equals
    the vertex test in both directions (shared rows, one extra cut, a looser copy)."""
    rng = np.random.default_rng(7)
    n = 4
    P, centre, _ = random_polytope(rng, n, m=4 * n)
    cut = HPolytope(P.A[:1] * -1.0, -(P.A[0] @ centre) * np.ones(1))  # half of P
    half = ops.intersection(P, cut)
    assert ops.is_subset(half, P) and not ops.is_subset(P, half)
    looser = HPolytope(P.A, P.b + 0.1)
    assert ops.is_subset(P, looser) and not ops.is_subset(looser, P)
    for inner, outer in [(half, P), (P, half), (P, looser), (looser, P)]:
        V = qhull_vertices(inner, ops.chebyshev_ball(inner)[0])
        Ao, bo, _ = ops.unit_rows(outer)
        assert ops.is_subset(inner, outer) == bool(np.all(V @ Ao.T <= bo + 1e-9))


@pytest.mark.parametrize("seed", range(3))
def test_lp_redundancy_never_enlarges_the_set_among_nearly_parallel_rows(seed, method):
    """A row nearly parallel to a facet and tighter than it by ~1e-7 somewhere (within HiGHS'
    tolerance) must not be dropped in favour of the facet: every row dropped is implied by
    the kept ones (checked exactly by the vertices of the result)."""
    rng = np.random.default_rng(seed)
    n = 5
    P, centre, _ = random_polytope(rng, n, m=4 * n)
    P = ops.remove_redundancy(P, method="lp")
    tilt = rng.normal(size=(P.n_constraints, n)) * 1e-7
    near = P.A + tilt
    near /= np.linalg.norm(near, axis=1)[:, None]
    Q = HPolytope(np.vstack([P.A, near]), np.concatenate([P.b, P.b - 1e-8]))
    R = ops.remove_redundancy(Q, method="lp")
    V = qhull_vertices(R, centre)  # vertices of the (possibly enlarged) result
    slack = V @ ops.unit_rows(Q)[0].T - ops.unit_rows(Q)[1]
    assert slack.max() <= 1e-9  # R ⊆ Q: no row was dropped that cuts R


def test_lp_redundancy_of_an_empty_and_a_flat_set():
    n = 5
    box = HPolytope.box(np.zeros(n), np.ones(n))
    empty = HPolytope(np.vstack([box.A, -np.eye(n)[:1]]), np.append(box.b, -2.0))
    assert ops.is_empty(ops.remove_redundancy(empty, method="lp"))
    flat = HPolytope(np.vstack([box.A, np.eye(n)[:1]]), np.append(box.b, 0.0))
    R = ops.remove_redundancy(flat, method="lp")
    assert same_set(R, flat)


def test_row_blocks_find_the_factors():
    A = np.array([[1.0, 0, 1, 0, 0], [0, 1, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0, 1, 1]])
    blocks = sorted(tuple(b) for b in product.row_blocks(A))
    assert blocks == [(0, 2), (1,), (3, 4)]


def test_product_reduction_equals_the_whole_reduction():
    rng = np.random.default_rng(3)
    P1, _, _ = random_polytope(rng, 2)
    P2, _, _ = random_polytope(rng, 3)
    A = np.zeros((P1.n_constraints + P2.n_constraints, 5))
    A[:P1.n_constraints, :2] = P1.A
    A[P1.n_constraints:, 2:] = P2.A
    P = HPolytope(A, np.concatenate([P1.b, P2.b]))
    R = ops.remove_redundancy(P)  # block route
    whole = ops.remove_redundancy(P, method="vertices")
    assert R.n_constraints == whole.n_constraints
    assert same_set(R, whole)
    assert R.vertices is not None and len(R.vertices) == len(whole.vertices)


def _double_integrators(k: int, dt: float = 0.5):
    A = np.kron(np.eye(k), [[1.0, dt], [0.0, 1.0]])
    B = np.kron(np.eye(k), [[dt * dt / 2], [dt]])
    return A, B


def test_block_preimage_equals_the_lifted_projection():
    rng = np.random.default_rng(5)
    A, B = _double_integrators(2)
    S = HPolytope.box([-1, -1, -1, -1], [1, 1, 1, 1])
    P2, _, _ = random_polytope(rng, 2, scale=0.5)
    rows = np.zeros((P2.n_constraints, 4))
    rows[:, [2, 3]] = P2.A  # a polygon in (p2, v2): still one row per block
    S = HPolytope(np.vstack([S.A, rows]), np.concatenate([S.b, P2.b]))
    U = HPolytope.box([-1, -1], [1, 1])
    W = HPolytope.box(-0.02 * np.ones(4), 0.02 * np.ones(4))
    blocked = ops.preimage_robust(S, A, B, U, W)
    target = ops.pontryagin_difference(S, W)
    lifted = HPolytope(np.vstack([np.hstack([target.A @ A, target.A @ B]),
                                  np.hstack([np.zeros((4, 4)), U.A])]),
                       np.concatenate([target.b, U.b]))
    exact = ops.project(lifted, 4)
    assert same_set(blocked, exact, 1e-6)
    # and points sampled just outside are rejected
    for _ in range(200):
        x = rng.uniform(-3, 3, size=4)
        if not exact.contains(x, 1e-6):
            assert not blocked.contains(x, -1e-6) or exact.contains(x, 1e-4)


@pytest.mark.parametrize("seed", range(6))
def test_overlap_certificate_agrees_with_the_chebyshev_lp(seed):
    rng = np.random.default_rng(seed)
    n = 2 + seed % 3
    P, centre, _ = random_polytope(rng, n)
    P = ops.with_vertices(P)
    decided = 0
    for shift in np.linspace(0.0, 6.0, 13):
        d = rng.normal(size=n)
        d /= np.linalg.norm(d)
        Q = HPolytope(P.A, P.b + P.A @ (shift * d))  # a translate, no cached vertices
        answer = ops.overlap_certificate(P, Q)
        truth = ops.has_interior(ops.intersection(HPolytope(P.A, P.b), Q))
        if answer is not None:
            decided += 1
            assert answer == truth
    assert decided > 0
