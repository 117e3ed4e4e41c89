"""Exact polytope operations, each against sampling or an independent oracle (Qhull, SciPy LPs).

Every approximation direction is tested both ways where the operation is exact: a point that
should be in the result is, and a point outside it by 1e-3 is not.
"""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import qhull_hull, qhull_vertices, random_polytope, sample_box, sample_in
from scipy.optimize import linprog

from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope

DIMS = [1, 2, 3, 4]


def bare(P: HPolytope) -> HPolytope:
    """``P`` without cached vertices (LP / closed-form paths)."""
    return HPolytope(P.A, P.b)


def skew(P: HPolytope) -> HPolytope:
    """``P`` with a redundant oblique row: no cache, not recognised as a box (cdd paths)."""
    return HPolytope(np.vstack([P.A, np.ones(P.dim)]), np.append(P.b, 1e3))


FORMS = [pytest.param(lambda P: P, id="cached"), pytest.param(bare, id="bare"),
         pytest.param(skew, id="skew")]


def scipy_support(P: HPolytope, d: np.ndarray) -> float:
    res = linprog(-d, A_ub=P.A, b_ub=P.b, bounds=(None, None), method="highs")
    assert res.status == 0
    return -res.fun


def classify(A: np.ndarray, b: np.ndarray, X: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    return np.all(X @ A.T <= b + tol, axis=1)


def same_set(P: HPolytope, A_ref: np.ndarray, b_ref: np.ndarray, probe: np.ndarray,
             margin: float = 1e-6) -> None:
    """Probe points farther than ``margin`` from the reference boundary classify alike."""
    An = A_ref / np.linalg.norm(A_ref, axis=1, keepdims=True)
    bn = b_ref / np.linalg.norm(A_ref, axis=1)
    depth = (probe @ An.T - bn).max(axis=1)
    clear = np.abs(depth) > margin
    ours = ops.contains_point(P, probe[clear])
    np.testing.assert_array_equal(ours, depth[clear] < 0)


# ----------------------------------------------------------------------------- Chebyshev & co


def test_chebyshev_ball_of_a_box_and_a_triangle():
    centre, radius = ops.chebyshev_ball(HPolytope.box([0, 0], [1, 2]))
    assert radius == pytest.approx(0.5)
    assert centre[0] == pytest.approx(0.5)
    tri = HPolytope(np.array([[-1.0, 0], [0, -1], [1, 1]]), np.array([0.0, 0, 1]))
    centre, radius = ops.chebyshev_ball(tri)
    r = 1 / (2 + np.sqrt(2))
    assert radius == pytest.approx(r, abs=1e-9)
    np.testing.assert_allclose(centre, [r, r], atol=1e-9)


def test_chebyshev_ball_degenerate_cases():
    point = HPolytope.box([0.3, 0.3], [0.3, 0.3])
    assert ops.chebyshev_ball(point)[1] == 0.0
    assert ops.chebyshev_ball(HPolytope.empty(2))[1] == -np.inf
    half = HPolytope(np.array([[1.0, 0.0]]), np.array([1.0]))
    centre, radius = ops.chebyshev_ball(half)
    assert radius == np.inf and centre[0] <= 1.0
    assert ops.chebyshev_ball(HPolytope.whole_space(3))[1] == np.inf


def test_row_scaling_does_not_change_the_radius():
    P = HPolytope(np.array([[1e6, 0], [-1, 0], [0, 3], [0, -1e-3]]), np.array([1e6, 0, 3, 0]))
    assert ops.chebyshev_ball(P)[1] == pytest.approx(0.5)


@pytest.mark.parametrize("form", FORMS)
def test_is_empty_respects_the_tolerance_both_ways(form):
    assert ops.is_empty(form(HPolytope.empty(3)))
    assert not ops.is_empty(form(HPolytope.box([0, 0], [1, 1])))
    assert not ops.is_empty(form(HPolytope.box([1, 1], [1, 1])))  # a point is not empty
    assert ops.is_empty(form(HPolytope.box([1, 1], [0, 1])))  # lower > upper
    gap = HPolytope(np.array([[1.0], [-1.0]]), np.array([-1e-3, 0.0]))  # x ≤ −1e-3, x ≥ 0
    assert ops.is_empty(gap)
    touching = HPolytope(np.array([[1.0], [-1.0]]), np.array([-1e-12, 0.0]))
    assert not ops.is_empty(touching)
    zero_row = HPolytope(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([-1.0, 1.0]))
    assert ops.is_empty(zero_row)


@pytest.mark.parametrize("form", FORMS)
def test_has_interior(form):
    assert ops.has_interior(form(HPolytope.box([0, 0, 0], [1, 1, 1])))
    assert not ops.has_interior(form(HPolytope.box([0, 0], [1, 0])))  # segment
    assert not ops.has_interior(form(HPolytope.box([0, 0], [0, 0])))  # point
    assert not ops.has_interior(form(HPolytope.box([0, 0], [1, 1e-10])))  # thinner than tol
    assert ops.has_interior(form(HPolytope.box([0, 0], [1, 1e-3])))
    assert ops.has_interior(form(HPolytope.box([0, 0, 0], [1, 1e-3, 1])))
    assert not ops.has_interior(form(HPolytope.box([0, 0, 0], [1, 1e-10, 1])))
    assert not ops.has_interior(form(HPolytope.empty(2)))


def test_has_interior_trusts_a_lower_dimensional_cache():
    seg = HPolytope(HPolytope.box([0, 0], [1, 1]).A, HPolytope.box([0, 0], [1, 1]).b,
                    vertices=np.array([[0.0, 0.0], [1.0, 1.0]]))
    assert not ops.has_interior(seg)


def test_box_constructor_caches_its_corners():
    B = HPolytope.box([0, 1], [2, 1])  # flat along y: two distinct corners
    np.testing.assert_allclose(np.sort(B.vertices[:, 0]), [0, 2])
    assert HPolytope.box([1, 0], [0, 1]).vertices.shape == (0, 2)
    assert HPolytope.box(np.zeros(9), np.ones(9)).vertices is None
    assert len(HPolytope.box(np.zeros(3), np.ones(3)).vertices) == 8


def test_contains_point_uses_distances():
    P = HPolytope(np.array([[1e6, 0.0], [-1.0, 0.0], [0, 1], [0, -1]]), np.array([1e6, 0, 1, 0]))
    assert ops.contains_point(P, np.array([1 + 1e-10, 0.5]))
    assert not ops.contains_point(P, np.array([1 + 1e-6, 0.5]))
    np.testing.assert_array_equal(ops.contains_point(P, np.array([[0.5, 0.5], [2, 0.5]])),
                                  [True, False])


# ----------------------------------------------------------------------------- subset


@pytest.mark.parametrize("n", DIMS)
def test_is_subset_random_both_directions(n):
    rng = np.random.default_rng(200 + n)
    for _ in range(8):
        P, centre, half = random_polytope(rng, n)
        An = P.A / np.linalg.norm(P.A, axis=1, keepdims=True)
        bn = P.b / np.linalg.norm(P.A, axis=1)
        shrunk = HPolytope(An, bn - 0.05)
        assert ops.is_subset(shrunk, P)
        assert ops.is_subset(P, P)
        assert not ops.is_subset(P, shrunk)
        # a copy pushed out of one facet by 1e-3 is not a subset; by 1e-12 it is (tolerance)
        V = qhull_vertices(P, centre)
        facet = int(np.argmax(np.sum(np.abs(V @ An.T - bn) < 1e-9, axis=0)))
        for push, expected in [(1e-3, False), (1e-12, True)]:
            b = bn.copy()
            b[facet] += push
            assert ops.is_subset(HPolytope(An, b), P) is expected


def test_is_subset_with_lp_path_matches_vertex_path():
    rng = np.random.default_rng(5)
    P, centre, _ = random_polytope(rng, 3)
    Q, _, _ = random_polytope(rng, 3)
    V = qhull_vertices(P, centre)
    expected = bool(np.all(V @ Q.A.T <= Q.b + 1e-9))
    assert ops.is_subset(P, Q) is expected
    lifted = HPolytope(np.hstack([P.A, np.zeros((P.n_constraints, 2))]), P.b)  # 5-D, LP path
    box5 = HPolytope(np.vstack([np.hstack([P.A, np.zeros((P.n_constraints, 2))]),
                                np.hstack([np.zeros((4, 3)), np.vstack([np.eye(2), -np.eye(2)])])]),
                     np.concatenate([P.b, np.ones(4)]))
    assert ops.is_subset(box5, lifted)
    assert not ops.is_subset(lifted, box5)  # the cylinder is unbounded along the new axes


@pytest.mark.parametrize("form", FORMS)
def test_is_subset_degenerate_cases(form):
    unit = HPolytope.box([0, 0], [1, 1])
    assert ops.is_subset(form(HPolytope.empty(2)), unit)
    assert ops.is_subset(form(HPolytope.empty(2)), HPolytope.empty(2))
    assert not ops.is_subset(form(unit), HPolytope.empty(2))
    assert ops.is_subset(form(HPolytope.box([0.5, 0.5], [0.5, 0.5])), unit)
    assert ops.is_subset(form(HPolytope.box([0, 1], [1, 1])), unit)  # top edge
    assert not ops.is_subset(form(HPolytope.box([0, 1], [1.001, 1])), unit)
    assert ops.is_subset(form(unit), HPolytope.whole_space(2))


# ----------------------------------------------------------------------------- representations


@pytest.mark.parametrize("n", DIMS)
def test_vertices_match_qhull(n):
    rng = np.random.default_rng(300 + n)
    for _ in range(6):
        P, centre, _ = random_polytope(rng, n)
        V = ops.vertices(P)
        ref = qhull_vertices(P, centre)
        assert V.shape == ref.shape
        assert np.abs(V[:, None] - ref[None]).max(axis=2).min(axis=1).max() < 1e-7


@pytest.mark.parametrize("form", FORMS)
def test_vertices_of_degenerate_sets(form):
    np.testing.assert_allclose(ops.vertices(form(HPolytope.box([1, 2, 3], [1, 2, 3]))),
                               [[1, 2, 3]])
    seg = ops.vertices(form(HPolytope.box([0, 2], [1, 2])))
    np.testing.assert_allclose(seg[np.argsort(seg[:, 0])], [[0, 2], [1, 2]])
    assert ops.vertices(form(HPolytope.empty(3))).shape == (0, 3)
    assert len(ops.vertices(form(HPolytope.box(np.zeros(3), np.ones(3))))) == 8
    with pytest.raises(ValueError):
        ops.vertices(HPolytope(np.array([[1.0, 0.0]]), np.array([1.0])))
    with pytest.raises(ValueError):
        ops.vertices(HPolytope.whole_space(2))


def test_with_vertices_attaches_and_keeps_the_h_form():
    P = HPolytope.box([0, 0], [1, 1])
    Pv = ops.with_vertices(P)
    assert Pv.A is P.A and len(Pv.vertices) == 4
    assert ops.vertices(Pv) is Pv.vertices
    with pytest.raises(ValueError):
        Pv.vertices[0, 0] = 5.0  # read-only


def _is_extreme(pts: np.ndarray, i: int) -> bool:
    """Oracle: ``pts[i]`` is not a convex combination of the other points (LP feasibility)."""
    others = np.delete(pts, i, axis=0)
    A_eq = np.vstack([others.T, np.ones(len(others))])
    res = linprog(np.zeros(len(others)), A_eq=A_eq, b_eq=np.append(pts[i], 1.0),
                  bounds=(0, None), method="highs")
    return res.status != 0


@pytest.mark.parametrize("n", DIMS)
def test_from_vertices_against_support_and_sampling(n):
    rng = np.random.default_rng(400 + n)
    for _ in range(5):
        pts = rng.normal(size=(4 * n + 3, n))
        H = ops.from_vertices(pts)
        # the support function of a hull is the max over its points: equal in every direction
        D = rng.normal(size=(30, n))
        ours = np.array([scipy_support(HPolytope(H.A, H.b), d) for d in D])
        np.testing.assert_allclose(ours, (pts @ D.T).max(axis=0), atol=1e-8)
        # convex combinations of the points are inside
        w = rng.dirichlet(np.ones(len(pts)), size=500)
        assert np.all(ops.contains_point(H, w @ pts))
        # the cached vertices are exactly the extreme input points
        ours = {int(np.flatnonzero(np.all(np.isclose(pts, v), axis=1))[0]) for v in H.vertices}
        assert ours == {i for i in range(len(pts)) if _is_extreme(pts, i)}


def test_from_vertices_of_many_points_keeps_every_facet():
    # regression: cdd's floating-point V → H dropped most facets of large point sets
    rng = np.random.default_rng(704)
    P, cp, _ = random_polytope(rng, 4)
    Q, cq, _ = random_polytope(rng, 4, scale=0.3)
    VP, VQ = qhull_vertices(P, cp), qhull_vertices(Q, cq)
    sums = (VP[:, None] + VQ[None]).reshape(-1, 4)
    H = ops.from_vertices(sums)
    D = rng.normal(size=(40, 4))
    ours = np.array([scipy_support(HPolytope(H.A, H.b), d) for d in D])
    np.testing.assert_allclose(ours, (sums @ D.T).max(axis=0), atol=1e-7)


def test_from_vertices_falls_back_to_cdd_when_qhull_gives_up(monkeypatch):
    from stmpc.errors import SolverError
    from stmpc.geometry import qhull_adapter

    def refuse(points):
        raise SolverError("refused")

    rng = np.random.default_rng(41)
    pts = rng.normal(size=(12, 3))
    monkeypatch.setattr(qhull_adapter, "hull", refuse)
    H = ops.from_vertices(pts)
    D = rng.normal(size=(30, 3))
    ours = np.array([scipy_support(HPolytope(H.A, H.b), d) for d in D])
    np.testing.assert_allclose(ours, (pts @ D.T).max(axis=0), atol=1e-8)
    assert {i for i in range(len(pts)) if _is_extreme(pts, i)} == {
        int(np.flatnonzero(np.all(np.isclose(pts, v), axis=1))[0]) for v in H.vertices}


def test_from_vertices_degenerate_hulls():
    P = ops.from_vertices(np.array([[0.5, 0.2]]))
    assert ops.contains_point(P, np.array([0.5, 0.2]))
    assert not ops.contains_point(P, np.array([0.5, 0.2 + 1e-3]))
    seg = ops.from_vertices(np.array([[0.0, 0.0], [0.5, 0.5], [1.0, 1.0]]))  # collinear
    assert len(seg.vertices) == 2
    assert ops.contains_point(seg, np.array([0.25, 0.25]))
    assert not ops.contains_point(seg, np.array([0.25, 0.25 + 1e-3]))
    square = np.array([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1], [0.5, 0.5, 1.0]])
    flat = ops.from_vertices(square)  # a square in the plane z = 1
    assert len(flat.vertices) == 4
    assert ops.contains_point(flat, np.array([0.3, 0.7, 1.0]))
    assert not ops.contains_point(flat, np.array([0.3, 0.7, 1.001]))
    assert ops.is_empty(ops.from_vertices(np.zeros((0, 2))))


@pytest.mark.parametrize("n", DIMS)
def test_remove_redundancy_keeps_the_set_and_only_facets(n):
    rng = np.random.default_rng(500 + n)
    for _ in range(6):
        P, centre, half = random_polytope(rng, n)
        # add redundant rows: loosened copies, positive combinations, zero rows, duplicates
        W = rng.uniform(0.1, 1, size=(5, P.n_constraints))
        extra_A = np.vstack([P.A * 3.0, W @ P.A, np.zeros((1, n)), P.A[:2]])
        extra_b = np.concatenate([P.b * 3.0 + 1.0, W @ P.b + 0.01, [2.0], P.b[:2]])
        Q = HPolytope(np.vstack([P.A, extra_A]), np.concatenate([P.b, extra_b]))
        R = ops.remove_redundancy(Q)
        same_set(R, P.A, P.b, sample_box(rng, centre, 1.5 * half, 3000))
        n_facets = 2 if n == 1 else len(np.unique(np.round(
            qhull_hull(qhull_vertices(P, centre))[0], 6), axis=0))
        assert R.n_constraints == n_facets
        np.testing.assert_allclose(np.linalg.norm(R.A, axis=1), 1.0)


def test_remove_redundancy_degenerate():
    assert ops.is_empty(ops.remove_redundancy(
        HPolytope(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([-1.0, 1.0]))))
    seg = ops.remove_redundancy(HPolytope(
        np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1], [1, 1]]), np.array([1.0, 0, 0, 0, 5])))
    assert ops.contains_point(seg, np.array([0.5, 0.0]))
    assert not ops.contains_point(seg, np.array([0.5, 1e-3]))
    assert seg.n_constraints == 4
    halfplane = ops.remove_redundancy(HPolytope(np.array([[1.0, 0], [2, 0]]), np.array([1.0, 5])))
    assert halfplane.n_constraints == 1


# ----------------------------------------------------------------------------- maps and sums


@pytest.mark.parametrize("n", DIMS)
def test_affine_map_invertible(n):
    rng = np.random.default_rng(600 + n)
    P, centre, half = random_polytope(rng, n)
    M = np.eye(n) + 0.5 * rng.normal(size=(n, n))
    c = rng.normal(size=n)
    image = ops.affine_map(P, M, c)
    X = sample_in(rng, P, centre, half, 500)
    assert np.all(ops.contains_point(image, X @ M.T + c))
    Y = sample_box(rng, M @ centre + c, 3 * half * np.abs(M).sum(), 3000)
    pre = np.linalg.solve(M, (Y - c).T).T
    depth = ((pre @ P.A.T - P.b) / np.linalg.norm(P.A, axis=1)).max(axis=1)
    clear = np.abs(depth) > 1e-6
    np.testing.assert_array_equal(ops.contains_point(image, Y[clear], tol=0.0), depth[clear] < 0)
    Pv = ops.with_vertices(P)
    np.testing.assert_allclose(ops.affine_map(Pv, M, c).vertices, Pv.vertices @ M.T + c)


def test_affine_map_singular_and_rectangular():
    rng = np.random.default_rng(601)
    P, centre, half = random_polytope(rng, 3)
    V = qhull_vertices(P, centre)
    M = np.array([[1.0, 2.0, 0.0], [0.5, 0.0, 1.0]])  # onto the plane
    image = ops.affine_map(P, M, np.array([1.0, -1.0]))
    A_ref, b_ref = qhull_hull(V @ M.T + [1.0, -1.0])
    same_set(image, A_ref, b_ref, sample_box(rng, M @ centre + [1, -1], 10 * half, 3000))
    rank1 = np.array([[1.0, 1.0], [2.0, 2.0]])
    seg = ops.affine_map(HPolytope.box([0, 0], [1, 1]), rank1)
    assert len(seg.vertices) == 2
    assert ops.contains_point(seg, np.array([1.0, 2.0]))
    assert not ops.contains_point(seg, np.array([1.0, 2.0 + 1e-3]))
    lifted = ops.affine_map(HPolytope.box([0], [1]), np.array([[1.0], [1.0]]))  # R → R²
    assert ops.contains_point(lifted, np.array([0.5, 0.5]))
    assert not ops.contains_point(lifted, np.array([0.5, 0.501]))


@pytest.mark.parametrize("n", DIMS)
def test_minkowski_sum_exact(n):
    rng = np.random.default_rng(700 + n)
    for _ in range(4):
        P, cp, hp = random_polytope(rng, n)
        Q, cq, hq = random_polytope(rng, n, scale=0.3)
        S = ops.minkowski_sum(P, Q)
        XP, XQ = sample_in(rng, P, cp, hp, 300), sample_in(rng, Q, cq, hq, 300)
        assert np.all(ops.contains_point(S, XP + XQ[rng.integers(0, len(XQ), len(XP))]))
        # support functions add: equality in many directions is equality of the sets
        D = rng.normal(size=(25, n))
        ours = ops.support(S, D)
        for d, h in zip(D, ours, strict=True):
            assert h == pytest.approx(scipy_support(P, d) + scipy_support(Q, d), abs=1e-7)
        # every vertex of the sum is a sum of vertices
        VP, VQ = qhull_vertices(P, cp), qhull_vertices(Q, cq)
        sums = (VP[:, None] + VQ[None]).reshape(-1, n)
        assert np.abs(S.vertices[:, None] - sums[None]).max(axis=2).min(axis=1).max() < 1e-7


@pytest.mark.parametrize("n", [3, 4])
def test_minkowski_sum_with_a_box_skips_only_non_vertices(n):
    rng = np.random.default_rng(720 + n)
    for flat in (False, True):
        P, cp, _ = random_polytope(rng, n)
        lo, hi = -rng.uniform(0.05, 0.3, n), rng.uniform(0.05, 0.3, n)
        if flat:
            hi[0] = lo[0]  # a box that is flat along the first axis
        box = HPolytope.box(lo, hi)
        fast = ops.minkowski_sum(P, box)
        VP = qhull_vertices(P, cp)
        corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(n, -1).T
        sums = (VP[:, None] + corners[None]).reshape(-1, n)
        D = rng.normal(size=(40, n))
        np.testing.assert_allclose(ops.support(fast, D), (sums @ D.T).max(axis=0), atol=1e-9)
        full = ops.from_vertices(sums)
        assert len(fast.vertices) == len(full.vertices)
    segment = ops.from_vertices(np.array([np.zeros(n), np.ones(n)]))  # lower-dimensional P
    S = ops.minkowski_sum(segment, HPolytope.box(-0.1 * np.ones(n), 0.1 * np.ones(n)))
    D = rng.normal(size=(40, n))
    ref = np.maximum(0.0, D.sum(axis=1)) + 0.1 * np.abs(D).sum(axis=1)
    np.testing.assert_allclose(ops.support(S, D), ref, atol=1e-9)


def test_minkowski_sum_hand_worked_and_degenerate():
    a = ops.from_vertices(np.array([[0.0, 0.0], [1.0, 0.0]]))
    b = ops.from_vertices(np.array([[0.0, 0.0], [1.0, 1.0]]))
    S = ops.minkowski_sum(a, b)  # parallelogram (0,0),(1,0),(2,1),(1,1)
    assert len(S.vertices) == 4
    assert ops.contains_point(S, np.array([1.5, 0.5]))
    assert not ops.contains_point(S, np.array([0.5, 0.5 + 1e-3]))
    point = HPolytope.box([2, 3], [2, 3])
    moved = ops.minkowski_sum(HPolytope.box([0, 0], [1, 1]), point)
    np.testing.assert_allclose(ops.bounding_box(moved), [[2, 3], [3, 4]])
    assert ops.is_empty(ops.minkowski_sum(HPolytope.empty(2), point))


# ----------------------------------------------------------------------------- differences


@pytest.mark.parametrize("form", FORMS)
def test_pontryagin_difference_of_boxes(form):
    D = ops.pontryagin_difference(HPolytope.box([0, 0], [1, 2]),
                                  form(HPolytope.box([-0.1, -0.2], [0.1, 0.2])))
    np.testing.assert_allclose(ops.bounding_box(D), [[0.1, 0.2], [0.9, 1.8]])
    assert ops.is_empty(ops.pontryagin_difference(HPolytope.box([0], [1]),
                                                  HPolytope.box([-1], [1])))


@pytest.mark.parametrize("n", DIMS)
@pytest.mark.parametrize("box_w", [True, False])
def test_pontryagin_difference_exact(n, box_w):
    rng = np.random.default_rng(800 + n + 10 * box_w)
    for _ in range(4):
        P, centre, half = random_polytope(rng, n)
        if box_w:
            W = HPolytope.box(-rng.uniform(0.05, 0.2, n), rng.uniform(0.05, 0.2, n))
        else:
            W = random_polytope(rng, n, scale=0.1)[0]
        WV = ops.vertices(W)
        D = ops.pontryagin_difference(P, W)
        DV = ops.vertices(D)
        # x + every vertex of W stays in P, for every vertex x of P ⊖ W
        assert np.all(ops.contains_point(P, (DV[:, None] + WV[None]).reshape(-1, n), tol=1e-8))
        # a point 1e-3 outside P ⊖ W (beyond one of its facets) fails for some w
        Dr = ops.remove_redundancy(D)
        for i in range(Dr.n_constraints):
            on_facet = Dr.vertices[np.abs(Dr.vertices @ Dr.A[i] - Dr.b[i]) < 1e-9]
            x = on_facet.mean(axis=0) + 1e-3 * Dr.A[i]
            assert not np.all(ops.contains_point(P, x + WV))


def test_support_agrees_with_lps_and_closed_forms():
    rng = np.random.default_rng(9)
    for n in DIMS:
        P, _, _ = random_polytope(rng, n)
        D = rng.normal(size=(6, n))
        ref = np.array([scipy_support(P, d) for d in D])
        np.testing.assert_allclose(ops.support(P, D), ref, atol=1e-8)
        np.testing.assert_allclose(ops.support(ops.with_vertices(P), D), ref, atol=1e-8)
        np.testing.assert_allclose(ops.support(P, D[:1]), ref[:1], atol=1e-8)
    for box in (HPolytope.box([-1, 0], [2, 3]), bare(HPolytope.box([-1, 0], [2, 3]))):
        np.testing.assert_allclose(ops.support(box, np.array([[1.0, -1.0], [-2, 0]])),
                                   [2.0, 2.0])
    assert np.all(ops.support(HPolytope.empty(2), np.eye(2)) == -np.inf)
    half = HPolytope(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(ops.support(half, np.array([[1.0, 0], [0, 1.0]])), [1.0, np.inf])


def test_box_bounds_detects_boxes_only():
    lo, hi = ops.box_bounds(HPolytope(np.array([[0, -2.0], [1, 0], [0, 4], [-3, 0]]),
                                      np.array([2.0, 1, 4, 0])))
    np.testing.assert_allclose(lo, [0, -1])
    np.testing.assert_allclose(hi, [1, 1])
    assert ops.box_bounds(HPolytope(np.array([[1.0, 1.0], [-1, 0], [0, -1], [1, 0]]),
                                    np.ones(4))) is None
    assert ops.box_bounds(HPolytope(np.array([[1.0, 0], [-1, 0], [0, 1]]), np.ones(3))) is None


@pytest.mark.parametrize("n", DIMS)
def test_bounding_box_matches_vertex_extremes(n):
    rng = np.random.default_rng(900 + n)
    P, centre, _ = random_polytope(rng, n)
    V = qhull_vertices(P, centre)
    lo, hi = ops.bounding_box(P)
    np.testing.assert_allclose(lo, V.min(axis=0), atol=1e-8)
    np.testing.assert_allclose(hi, V.max(axis=0), atol=1e-8)
    lo, hi = ops.bounding_box(HPolytope.empty(n))
    assert np.all(lo == np.inf) and np.all(hi == -np.inf)


# ----------------------------------------------------------------------------- projection


@pytest.mark.parametrize(("n", "keep"), [(2, 1), (3, 2), (4, 2), (4, 3), (6, 4), (5, 2)])
def test_project_matches_hull_of_projected_vertices(n, keep):
    rng = np.random.default_rng(1000 + 10 * n + keep)
    for _ in range(3 if n < 6 else 1):
        P, centre, half = random_polytope(rng, n, m=2 * n + 2)
        V = qhull_vertices(P, centre)
        A_ref, b_ref = qhull_hull(V[:, :keep])
        proj = ops.project(P, keep)
        same_set(proj, A_ref, b_ref, sample_box(rng, centre[:keep], 1.5 * half, 3000))
        D = rng.normal(size=(5, keep))
        np.testing.assert_allclose(ops.support(proj, D), (V[:, :keep] @ D.T).max(axis=0),
                                   atol=1e-7)


def test_project_unbounded_and_empty():
    # |x| ≤ 1, |y − z| ≤ 1 is unbounded along (0, 1, 1): onto (x, y) it is the strip |x| ≤ 1
    P = HPolytope(np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, -1], [0, -1, 1]]), np.ones(4))
    strip = ops.project(P, 2)
    assert ops.contains_point(strip, np.array([0.5, 1e6]))
    assert not ops.contains_point(strip, np.array([1.001, 0.0]))
    assert ops.is_empty(ops.project(HPolytope.empty(3), 2))
    cube = ops.with_vertices(HPolytope.box([0, 0, 0], [1, 2, 3]))
    np.testing.assert_allclose(ops.bounding_box(ops.project(cube, 1)), [[0], [1]])


# ----------------------------------------------------------------------------- robust preimage


def test_preimage_robust_hand_worked_1d():
    # x⁺ = x + u + w, S = [0, 10], U = [−1, 1], W = [−0.5, 0.5]: RPre = [−0.5, 10.5]
    R = ops.preimage_robust(HPolytope.box([0], [10]), np.eye(1), np.eye(1),
                            HPolytope.box([-1], [1]), HPolytope.box([-0.5], [0.5]))
    np.testing.assert_allclose(ops.bounding_box(R), [[-0.5], [10.5]])


def _robustly_steerable(x, S, A, B, U, W_vertices) -> bool:
    """Oracle: some u ∈ U keeps A x + B u + w ∈ S for every vertex w of W (LP over u)."""
    rows = [S.A @ B for _ in W_vertices]
    rhs = [S.b - S.A @ (A @ x + w) for w in W_vertices]
    res = linprog(np.zeros(B.shape[1]), A_ub=np.vstack(rows + [U.A]),
                  b_ub=np.concatenate(rhs + [U.b]), bounds=(None, None), method="highs")
    return res.status == 0


@pytest.mark.parametrize(("n", "m"), [(2, 1), (3, 2)])
def test_preimage_robust_against_per_state_lps(n, m):
    rng = np.random.default_rng(1100 + n)
    A = np.eye(n) + 0.4 * rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    U = HPolytope.box(-np.ones(m), np.ones(m))
    W = HPolytope.box(-0.1 * np.ones(n), 0.1 * np.ones(n))
    WV = ops.vertices(W)
    S, centre, half = random_polytope(rng, n)
    R = ops.remove_redundancy(ops.preimage_robust(S, A, B, U, W))
    lo, hi = ops.bounding_box(R)
    X = lo - 0.5 + (hi - lo + 1.0) * rng.uniform(size=(400, n))
    An = R.A / np.linalg.norm(R.A, axis=1, keepdims=True)
    depth = (X @ An.T - R.b / np.linalg.norm(R.A, axis=1)).max(axis=1)
    for x, d in zip(X, depth, strict=True):
        if abs(d) > 1e-6:
            assert _robustly_steerable(x, S, A, B, U, WV) == bool(d < 0)
    # the vertices of RPre are steerable (closed set), 1e-3 beyond a facet is not
    for v in R.vertices:
        assert _robustly_steerable(v, HPolytope(S.A, S.b + 1e-9), A, B, U, WV)
    for i in range(R.n_constraints):
        on = R.vertices[np.abs(R.vertices @ R.A[i] - R.b[i]) < 1e-9].mean(axis=0)
        assert not _robustly_steerable(on + 1e-3 * R.A[i], S, A, B, U, WV)


def test_preimage_robust_drone_is_the_known_strip():
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    S = HPolytope.box([12, -5], [14, 5])
    R = ops.preimage_robust(S, A, B, HPolytope.box([-2.5], [2.5]),
                            HPolytope.box([-0.05, -0.05], [0.05, 0.05]))
    lo, hi = ops.bounding_box(R)
    np.testing.assert_allclose([lo[1], hi[1]], [-7.45, 7.45])  # v + u ∈ [−4.95, 4.95]
    # without disturbance the set is strictly larger
    R0 = ops.preimage_robust(S, A, B, HPolytope.box([-2.5], [2.5]), None)
    assert ops.is_subset(R, R0) and not ops.is_subset(R0, R)


# ----------------------------------------------------------------------------- simple algebra


def test_intersection_and_split():
    rng = np.random.default_rng(13)
    P, centre, half = random_polytope(rng, 2)
    Q, _, _ = random_polytope(rng, 2)
    X = sample_box(rng, centre, half, 2000)
    inter = ops.intersection(P, Q)
    np.testing.assert_array_equal(ops.contains_point(inter, X),
                                  classify(P.A, P.b, X) & classify(Q.A, Q.b, X))
    reduced = ops.intersection(P, Q, reduce=True)
    assert reduced.n_constraints <= inter.n_constraints
    lower, upper = ops.split_by_halfspace(P, np.array([1.0, -1.0]), 0.3)
    inP = classify(P.A, P.b, X)
    s = X @ [1.0, -1.0]
    np.testing.assert_array_equal(ops.contains_point(lower, X, tol=0), inP & (s <= 0.3))
    np.testing.assert_array_equal(ops.contains_point(upper, X, tol=0), inP & (s >= 0.3))
