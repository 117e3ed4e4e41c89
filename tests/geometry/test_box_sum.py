"""The hull-free Minkowski sum with a box (ops._box_sum_by_segments) against Qhull."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope


def _product_of_polygons(k: int, rng) -> np.ndarray:
    angles = np.sort(rng.uniform(0, 2 * np.pi, size=k))
    polygon = np.c_[np.cos(angles), 0.4 * np.sin(angles)]
    return np.array([[a[0], c[0], a[1], c[1]] for a in polygon for c in polygon])


@pytest.mark.parametrize("n", [3, 4, 5])
def test_equals_the_hull_of_the_vertex_sums(n):
    rng = np.random.default_rng(n)
    for trial in range(12):
        points = _product_of_polygons(int(rng.integers(4, 10)), rng) if n == 4 and trial % 2 \
            else rng.normal(size=(int(rng.integers(n + 2, 30)), n))
        P = ops.from_vertices(points)
        lower, upper = -rng.uniform(0.01, 0.5, n), rng.uniform(0.01, 0.5, n)
        A, b, _ = ops.unit_rows(P)
        result = ops._box_sum_by_segments(A, b, ops.vertices(P), lower, upper, 1e-9)
        assert result is not None
        A2, b2, V2 = result
        corners = ops.vertices(HPolytope.box(lower, upper))
        reference = ops.from_vertices((ops.vertices(P)[:, None] + corners[None]).reshape(-1, n))
        directions = rng.normal(size=(300, n))
        expected = ops.support(reference, directions)
        np.testing.assert_allclose(ops.support(HPolytope(A2, b2), directions), expected,
                                   atol=1e-7)
        np.testing.assert_allclose((V2 @ directions.T).max(axis=0), expected, atol=1e-7)
        assert len(V2) == len(ops.vertices(reference))


def test_inconsistent_inputs_are_refused():
    rng = np.random.default_rng(7)
    P = ops.from_vertices(rng.normal(size=(20, 4)))
    A, b, _ = ops.unit_rows(P)
    V = ops.vertices(P)
    lower, upper = -0.1 * np.ones(4), 0.1 * np.ones(4)
    assert ops._box_sum_by_segments(A, b, V, lower, upper, 1e-9) is not None
    # A redundant row touches fewer than n vertices.
    redundant = (np.vstack([A, A[:1]]), np.concatenate([b, b[:1] + 1.0]))
    assert ops._box_sum_by_segments(*redundant, V, lower, upper, 1e-9) is None
    # A point outside the rows is not a vertex of that polytope.
    outside = np.vstack([V, V.mean(axis=0) + 10 * A[0]])
    assert ops._box_sum_by_segments(A, b, outside, lower, upper, 1e-9) is None


@pytest.mark.parametrize(("n", "m"), [(2, 1), (3, 2),
                                      pytest.param(4, 2, marks=pytest.mark.slow)])
def test_preimage_by_zonotope_equals_the_projection(n, m):
    rng = np.random.default_rng(40 + n)
    for _ in range(8):
        A = np.eye(n) + 0.3 * rng.normal(size=(n, n))
        B = rng.normal(size=(n, m))
        U = HPolytope.box(-rng.uniform(0.5, 2, m), rng.uniform(0.5, 2, m))
        S = ops.from_vertices(rng.normal(size=(3 * n + 4, n)) * 3)
        AS, bS, _ = ops.unit_rows(S)
        direct = ops._preimage_by_zonotope(AS, bS, A, B, U, 1e-9)
        assert direct is not None
        lifted = HPolytope(np.vstack([np.hstack([AS @ A, AS @ B]),
                                      np.hstack([np.zeros((U.n_constraints, n)), U.A])]),
                           np.concatenate([bS, U.b]))
        projected = ops.project(lifted, n)
        directions = rng.normal(size=(200, n))
        np.testing.assert_allclose(ops.support(HPolytope(direct.A, direct.b), directions),
                                   ops.support(projected, directions), atol=1e-7)
