"""The cdd adapter: hand-worked conversions, degenerate sets, and Qhull as an independent oracle."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import qhull_vertices, random_polytope

from stmpc.geometry import cdd_adapter


def _sorted_rows(V):
    return V[np.lexsort(V.T[::-1])]


def test_square_vertices():
    A = np.vstack([np.eye(2), -np.eye(2)])
    pts, rays, lines = cdd_adapter.h_to_v(A, np.array([1.0, 2.0, 0.0, 0.0]))
    np.testing.assert_allclose(_sorted_rows(pts), [[0, 0], [0, 2], [1, 0], [1, 2]])
    assert rays.shape == (0, 2) and lines.shape == (0, 2)


def test_point_given_by_opposite_rows():
    A = np.vstack([np.eye(2), -np.eye(2)])
    pts, _, _ = cdd_adapter.h_to_v(A, np.array([0.5, -1.0, -0.5, 1.0]))
    np.testing.assert_allclose(pts, [[0.5, -1.0]])


def test_empty_has_no_generator():
    pts, rays, lines = cdd_adapter.h_to_v(np.array([[1.0, 0.0], [-1.0, 0.0]]),
                                          np.array([-1.0, -1.0]))
    assert pts.shape == (0, 2) and rays.shape == (0, 2) and lines.shape == (0, 2)


def test_unbounded_sets_report_rays_or_lines():
    _, rays, lines = cdd_adapter.h_to_v(np.array([[1.0, 0.0]]), np.array([1.0]))
    assert len(rays) + len(lines) >= 1
    pts, _, lines = cdd_adapter.h_to_v(np.zeros((0, 3)), np.zeros(0))
    assert len(pts) == 1 and len(lines) == 3


def test_segment_hull_keeps_its_line_as_two_rows():
    A, b = cdd_adapter.v_to_h(np.array([[0.0, 0.0], [1.0, 1.0]]))
    inside = np.array([[0.5, 0.5], [0.0, 0.0], [1.0, 1.0]])
    outside = np.array([[0.5, 0.5 + 1e-3], [1.0 + 1e-3, 1.0 + 1e-3], [-1e-3, -1e-3]])
    assert np.all(inside @ A.T <= b + 1e-12)
    assert np.all(np.any(outside @ A.T > b + 1e-6, axis=1))


def test_point_hull_has_no_trivial_rows():
    A, b = cdd_adapter.v_to_h(np.array([[0.5, 0.2]]))
    assert np.all(np.abs(A).max(axis=1) > 0)
    assert np.all([[0.5, 0.2]] @ A.T <= b + 1e-12)
    assert np.all(np.any(np.array([[0.5, 0.2 + 1e-3], [0.5 + 1e-3, 0.2]]) @ A.T > b, axis=1))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_vertices_agree_with_qhull(n):
    rng = np.random.default_rng(10 + n)
    for _ in range(10):
        P, centre, _ = random_polytope(rng, n)
        pts, rays, lines = cdd_adapter.h_to_v(P.A, P.b)
        ref = qhull_vertices(P, centre)
        assert len(rays) == len(lines) == 0
        assert len(pts) == len(ref)
        dist = np.abs(pts[:, None, :] - ref[None, :, :]).max(axis=2)
        assert np.all(dist.min(axis=1) < 1e-7)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_hull_round_trip(n):
    rng = np.random.default_rng(20 + n)
    for _ in range(10):
        P, centre, half = random_polytope(rng, n)
        pts, _, _ = cdd_adapter.h_to_v(P.A, P.b)
        A, b = cdd_adapter.v_to_h(pts)
        probe = centre + half * rng.uniform(-1, 1, size=(2000, n))
        ours = np.all(probe @ A.T <= b + 1e-9, axis=1)
        truth = np.all(probe @ P.A.T <= P.b + 1e-9, axis=1)
        assert np.array_equal(ours, truth)


def test_canonical_removes_redundant_rows_and_finds_equalities():
    # x ≤ 1, −x ≤ 1, y ≤ 0, −y ≤ 0 (an equality), and a redundant x ≤ 5
    A = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1], [1, 0]])
    b = np.array([1.0, 1, 0, 0, 5])
    A2, b2 = cdd_adapter.canonical_h(A, b)
    assert len(b2) == 4
    assert not np.any(np.all(np.isclose(np.hstack([A2, b2[:, None]]), [1, 0, 5]), axis=1))


def test_block_elimination_projects_a_simplex():
    # the simplex x, y, z ≥ 0, x + y + z ≤ 1 projects onto the triangle x, y ≥ 0, x + y ≤ 1
    A = np.array([[-1.0, 0, 0], [0, -1, 0], [0, 0, -1], [1, 1, 1]])
    A2, b2 = cdd_adapter.eliminate(A, np.array([0.0, 0, 0, 1]), [2])
    probe = np.random.default_rng(3).uniform(-0.5, 1.5, size=(3000, 2))
    truth = (probe[:, 0] >= 0) & (probe[:, 1] >= 0) & (probe.sum(axis=1) <= 1)
    assert np.array_equal(np.all(probe @ A2.T <= b2 + 1e-12, axis=1), truth)


@pytest.mark.parametrize(("n", "keep"), [(3, 2), (4, 2), (5, 3)])
def test_block_elimination_of_random_polytopes(n, keep):
    rng = np.random.default_rng(60 + n)
    P, centre, half = random_polytope(rng, n, m=2 * n)
    A2, b2 = cdd_adapter.canonical_h(*cdd_adapter.eliminate(P.A, P.b, list(range(keep, n))))
    V = qhull_vertices(P, centre)[:, :keep]
    # support in many directions (LPs over the eliminated system) equals the projected vertices'
    from scipy.optimize import linprog

    for d in rng.normal(size=(15, keep)):
        res = linprog(-d, A_ub=A2, b_ub=b2, bounds=(None, None), method="highs")
        assert res.status == 0
        assert -res.fun == pytest.approx((V @ d).max(), abs=1e-7)
