"""The planar fast paths against the general routes (cdd / Qhull) and sampling."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import qhull_vertices, random_polytope, sample_box

from stmpc.geometry import ops, planar
from stmpc.geometry.polytope import HPolytope


def test_clip_square_by_a_diagonal_hand_worked():
    square = ops.with_vertices(HPolytope.box([0, 0], [1, 1]))
    a = np.array([1.0, 1.0]) / np.sqrt(2)
    tri = ops.clip(square, a, 1 / np.sqrt(2))  # x + y ≤ 1
    V = tri.vertices[np.lexsort(tri.vertices.T[::-1])]
    np.testing.assert_allclose(V, [[0, 0], [0, 1], [1, 0]], atol=1e-12)
    assert tri.n_constraints == 3  # x ≤ 1 and y ≤ 1 became redundant


def test_clip_degenerate_results():
    square = ops.with_vertices(HPolytope.box([0, 0], [1, 1]))
    edge = ops.clip(square, np.array([1.0, 0.0]), 0.0)  # x ≤ 0: the left edge
    assert not ops.has_interior(edge) and len(edge.vertices) == 2
    assert ops.contains_point(edge, np.array([0.0, 0.5]))
    assert not ops.contains_point(edge, np.array([1e-3, 0.5]))
    corner = ops.clip(square, np.array([1.0, 1.0]), 0.0)  # x + y ≤ 0: the corner
    np.testing.assert_allclose(corner.vertices, [[0.0, 0.0]], atol=1e-12)
    assert ops.is_empty(ops.clip(square, np.array([1.0, 0.0]), -0.5))
    assert ops.clip(square, np.array([1.0, 0.0]), 2.0).n_constraints == 4
    assert ops.clip(square, np.zeros(2), 1.0) is square
    assert ops.is_empty(ops.clip(square, np.zeros(2), -1.0))


@pytest.mark.parametrize("seed", range(5))
def test_clip_matches_the_stacked_set(seed):
    rng = np.random.default_rng(seed)
    P, centre, half = random_polytope(rng, 2)
    Pv = ops.with_vertices(P)
    for _ in range(5):
        a = rng.normal(size=2)
        beta = float(a @ (centre + rng.uniform(-0.8, 0.8, 2)))
        C = ops.clip(Pv, a, beta)
        X = sample_box(rng, centre, half, 3000)
        truth = ops.contains_point(P, X, tol=0.0) & (X @ a <= beta)
        margin = np.minimum(np.abs(X @ a - beta) / np.linalg.norm(a),
                            np.abs((X @ P.A.T - P.b) / np.linalg.norm(P.A, axis=1)).min(axis=1))
        clear = margin > 1e-7
        np.testing.assert_array_equal(ops.contains_point(C, X[clear]), truth[clear])
        ref = qhull_vertices(HPolytope(np.vstack([P.A, a]), np.append(P.b, beta)),
                             ops.chebyshev_ball(HPolytope(np.vstack([P.A, a]),
                                                          np.append(P.b, beta)))[0])
        assert len(C.vertices) == len(ref)
        assert np.abs(C.vertices[:, None] - ref[None]).max(axis=2).min(axis=1).max() < 1e-9
        assert C.n_constraints == len(ref)  # a polygon has as many edges as vertices


@pytest.mark.parametrize("seed", range(5))
def test_planar_minkowski_equals_the_hull_of_vertex_sums(seed):
    rng = np.random.default_rng(50 + seed)
    P, cp, _ = random_polytope(rng, 2)
    Q, cq, _ = random_polytope(rng, 2, scale=0.3)
    VP, VQ = qhull_vertices(P, cp), qhull_vertices(Q, cq)
    fast = ops.minkowski_sum(P, Q)  # planar route
    general = ops.from_vertices((VP[:, None] + VQ[None]).reshape(-1, 2))  # Qhull route
    D = rng.normal(size=(40, 2))
    np.testing.assert_allclose(ops.support(fast, D), ops.support(general, D), atol=1e-9)
    assert len(fast.vertices) == len(general.vertices) == fast.n_constraints


def test_planar_minkowski_of_two_boxes_dedupes_coinciding_sums():
    S = ops.minkowski_sum(HPolytope.box([0, 0], [1, 1]), HPolytope.box([0, 0], [1, 1]))
    assert len(S.vertices) == 4 and S.n_constraints == 4
    np.testing.assert_allclose(ops.bounding_box(S), [[0, 0], [2, 2]])


def test_intersection_fast_path_keeps_the_set():
    rng = np.random.default_rng(9)
    P, centre, half = random_polytope(rng, 2)
    tri = HPolytope(np.array([[1.0, 0.2], [-0.3, 1.0], [-0.7, -1.0]]),
                    np.array([1.0, 1.0, 1.0]) + np.array([[1.0, 0.2], [-0.3, 1.0],
                                                          [-0.7, -1.0]]) @ centre)
    fast = ops.intersection(ops.with_vertices(P), tri)
    assert fast.vertices is not None
    X = sample_box(rng, centre, half, 4000)
    stacked = ops.intersection(P, tri)
    assert stacked.vertices is None
    inside = ops.contains_point(stacked, X, tol=0.0)
    depth = np.maximum(((X @ P.A.T - P.b) / np.linalg.norm(P.A, axis=1)).max(axis=1),
                       ((X @ tri.A.T - tri.b) / np.linalg.norm(tri.A, axis=1)).max(axis=1))
    clear = np.abs(depth) > 1e-7
    np.testing.assert_array_equal(ops.contains_point(fast, X[clear]), inside[clear])


def test_is_full_and_dedupe_normals():
    assert planar.is_full(np.array([[0, 0], [1, 0], [0, 1.0]]), 1e-9)
    assert not planar.is_full(np.array([[0, 0], [1, 1], [2, 2.0]]), 1e-9)
    assert not planar.is_full(np.array([[0, 0], [1, 0], [0.5, 1e-12]]), 1e-9)
    A = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    A2, b2 = planar.dedupe_normals(A, np.array([3.0, 1.0, 2.0]))
    np.testing.assert_allclose(A2, [[1, 0], [0, 1]])
    np.testing.assert_allclose(b2, [2.0, 1.0])
