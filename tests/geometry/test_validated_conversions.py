"""Validated vertex/facet conversion (geometry/cdd_adapter.py) and the exact route (exact.py).

The inputs in ``data/cdd_failures.npz`` are the ones on which pycddlib's floating-point double
description failed before the checks existed:

* ``spurious_rays``: a bounded 4-D polytope with nearly parallel rows (random normals and
  copies perturbed by 1e-7) for which cdd returned rays of size ~1e-11, so
  ``ops.remove_redundancy`` returned ``vertices=None`` and the cover test raised TypeError;
* ``octahedral_piece``: a 3-D belief piece (301 rows) after five steps with the octahedral
  ``W = {|w|₁ ≤ 0.02}``, for which cdd reported rays and ``ops.minkowski_sum`` raised
  "the polyhedron is unbounded";
* ``lost_vertices``: a 3-D piece (195 rows) for which cdd returned 11 of its 191 vertices, so
  the predicted belief missed reachable states (the outer approximation was broken).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from stmpc.geometry import cdd_adapter, cover, exact, ops
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.python_backend import PythonBackend

DATA = np.load(Path(__file__).parent / "data" / "cdd_failures.npz")
OCTAHEDRON = HPolytope(np.array(list(itertools.product([-1.0, 1.0], repeat=3))),
                       np.full(8, 0.02))


def _case(name: str) -> HPolytope:
    return HPolytope(DATA[f"{name}_A"], DATA[f"{name}_b"])


def _outside_hull(points: np.ndarray, X: np.ndarray) -> float:
    """Largest distance by which a point of ``X`` lies outside ``conv(points)`` (Qhull facets)."""
    h = ConvexHull(points)
    return float((X @ h.equations[:, :-1].T + h.equations[:, -1]).max())


def _exact_vertices(P: HPolytope) -> np.ndarray:
    A, b, _ = ops.unit_rows(P)
    pts, rays, lines = exact.h_to_v(A, b)
    assert len(rays) == 0 and len(lines) == 0
    return pts


@pytest.mark.parametrize("name", ["spurious_rays", "octahedral_piece", "lost_vertices"])
def test_cdd_failure_inputs_give_the_exact_vertex_hull(name):
    P = _case(name)
    A, b, _ = ops.unit_rows(P)
    pts, rays, lines = cdd_adapter.h_to_v(A, b)
    assert len(rays) == 0 and len(lines) == 0
    ref = _exact_vertices(P)
    assert _outside_hull(pts, ref) <= 1e-8  # no vertex lost
    assert _outside_hull(ref, pts) <= 1e-8  # no point outside the polytope


def test_spurious_rays_no_longer_drop_the_vertices_of_remove_redundancy():
    P = _case("spurious_rays")
    R = ops.remove_redundancy(P)
    assert R.vertices is not None and len(R.vertices) > P.dim
    # the cover test that raised TypeError: P against two halves of its bounding box
    lo, hi = ops.bounding_box(P)
    mid = (lo + hi) / 2
    left = HPolytope.box(lo - 1, np.r_[mid[0], hi[1:] + 1])
    right = HPolytope.box(np.r_[mid[0], lo[1:] - 1], hi + 1)
    assert cover.is_covered(P, [left, right])
    assert not cover.is_covered(P, [left])
    assert len(cover.union_difference(P, [left])) >= 1


def test_octahedral_disturbance_sum_of_a_many_row_piece_is_bounded():
    P = _case("octahedral_piece")
    S = ops.minkowski_sum(P, OCTAHEDRON)
    V = _exact_vertices(P)
    sums = (V[:, None, :] + ops.vertices(OCTAHEDRON)[None]).reshape(-1, 3)
    assert np.all(ops.contains_point(S, sums, tol=1e-8))


def test_one_step_image_contains_the_image_of_every_true_vertex():
    P = _case("lost_vertices")
    M = np.array([[0.9, 0.2, 0.0], [-0.1, 0.8, 0.3], [0.05, 0.0, 1.1]])
    backend = PythonBackend(M, np.eye(3)[:, :1], OCTAHEDRON)
    image = backend.step(P, np.array([0.1]))
    V = _exact_vertices(P)
    reach = (V @ M.T + np.array([0.1, 0, 0]))[:, None, :] + ops.vertices(OCTAHEDRON)[None]
    assert np.all(ops.contains_point(image, reach.reshape(-1, 3), tol=1e-8))


# ---------------------------------------------------------------------------------------------
# the checks themselves reject what they must


def _cube():
    A = np.vstack([np.eye(3), -np.eye(3)])
    V = np.array(list(itertools.product([0.0, 1.0], repeat=3)))
    return A, np.r_[np.ones(3), np.zeros(3)], V


def test_check_generators_accepts_the_true_vertices():
    A, b, V = _cube()
    z = np.zeros((0, 3))
    assert cdd_adapter.check_generators(A, b, V, z, z) is None


def test_check_generators_rejects_a_lost_vertex():
    A, b, V = _cube()
    z = np.zeros((0, 3))
    assert "vertices lost" in cdd_adapter.check_generators(A, b, V[:-1], z, z)


def test_check_generators_rejects_a_spurious_ray_and_a_point_outside():
    A, b, V = _cube()
    z = np.zeros((0, 3))
    assert "spurious" in cdd_adapter.check_generators(A, b, V, np.array([[1e-11, 0, 0]]), z)
    assert "spurious" in cdd_adapter.check_generators(A, b, V, z, np.array([[0, 0, 1.0]]))
    bad = V.copy()
    bad[0, 0] = -1e-6
    assert "violates" in cdd_adapter.check_generators(A, b, bad, z, z)


def test_check_generators_rejects_a_false_empty_and_a_lost_dimension():
    A, b, V = _cube()
    z = np.zeros((0, 3))
    assert "solution" in cdd_adapter.check_generators(A, b, z, z, z)
    assert cdd_adapter.check_generators(A, np.r_[np.ones(3), -2.0, 0, 0], z, z, z) is None
    square = V[V[:, 2] == 0]  # the bottom face only: flat, but the cube is not
    assert "wider" in cdd_adapter.check_generators(A, b, square, z, z)
    flat_b = np.r_[1.0, 1.0, 0.0, 0.0, 0.0, 0.0]  # the cube squashed to z = 0
    assert cdd_adapter.check_generators(A, flat_b, square, z, z) is None


def test_check_facets_rejects_a_lost_facet_and_an_untouched_row():
    A, b, V = _cube()
    assert cdd_adapter.check_facets(V, A, b) is None
    assert "unbounded" in cdd_adapter.check_facets(V, A[:-1], b[:-1])  # a lost facet
    assert "touches no" in cdd_adapter.check_facets(V, A, b + np.r_[0, 0, 0, 0, 0, 0.5])


def test_every_cdd_failure_falls_back_to_the_exact_route(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("Numerical inconsistency is found")

    monkeypatch.setattr(cdd_adapter, "_run_cdd", broken)
    before = cdd_adapter.routes["exact"]
    A, b, V = _cube()
    pts, rays, lines = cdd_adapter.h_to_v(A, b)
    assert len(rays) == 0 and len(lines) == 0
    assert sorted(map(tuple, pts)) == sorted(map(tuple, V))
    A2, b2 = cdd_adapter.v_to_h(V)
    assert cdd_adapter.check_facets(V, A2, b2) is None and len(A2) == 6
    assert cdd_adapter.routes["exact"] == before + 2


def test_a_float_result_that_fails_its_check_is_redone(monkeypatch):
    real = cdd_adapter.check_generators
    calls = []

    def reject_first(*args):
        calls.append(1)
        return "injected" if len(calls) == 1 else real(*args)

    monkeypatch.setattr(cdd_adapter, "check_generators", reject_first)
    A, b, V = _cube()
    pts, _, _ = cdd_adapter.h_to_v(A, b)
    assert len(calls) == 2 and len(pts) == 8


def test_canonical_form_repairs_a_dropped_row_and_a_wrong_equality():
    A, b, _ = _cube()
    A2, b2 = cdd_adapter._repair_canonical(A, b, A[:-1], b[:-1])  # z ≥ 0 wrongly dropped
    assert np.any(np.all(np.isclose(A2, [0, 0, -1]), axis=1))
    wrong = np.vstack([A, [[0, 0, -1.0]]])  # z ≥ 0 and z ≤ 0: a wrong implicit equality
    A3, b3 = cdd_adapter._repair_canonical(A, b, wrong, np.r_[b, -1.0])
    assert ops.contains_point(HPolytope(A3, b3), np.array([0.5, 0.5, 0.5]))
    assert not ops.contains_point(HPolytope(A3, b3), np.array([0.5, 0.5, 1.5]))


# ---------------------------------------------------------------------------------------------
# the exact route by hand


def test_exact_vertices_of_a_box_a_wedge_and_an_empty_set():
    A, b, V = _cube()
    pts, rays, lines = exact.h_to_v(A, b)
    assert sorted(map(tuple, pts)) == sorted(map(tuple, V)) and len(rays) == len(lines) == 0
    pts, rays, lines = exact.h_to_v(np.array([[1.0, 0.0]]), np.array([1.0]))
    assert pts.tolist() == [[1.0, 0.0]] and rays.tolist() == [[-1.0, 0.0]]
    assert np.allclose(np.abs(lines), [[0.0, 1.0]])
    pts, rays, lines = exact.h_to_v(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([-1.0, -1.0]))
    assert len(pts) == len(rays) == len(lines) == 0


def test_exact_vertices_are_exact_for_thirds():
    # x + y ≤ 1, x − 2y ≤ 0, −2x + y ≤ 0: a triangle with vertices (0,0), (2/3,1/3), (1/3,2/3)
    A = np.array([[1.0, 1.0], [1.0, -2.0], [-2.0, 1.0]])
    pts, _, _ = exact.h_to_v(A, np.array([1.0, 0.0, 0.0]))
    assert sorted(map(tuple, pts)) == [(0.0, 0.0), (1 / 3, 2 / 3), (2 / 3, 1 / 3)]


def test_exact_facets_of_a_segment_and_a_triangle():
    A, b = exact.v_to_h(np.array([[0.0, 0.0], [1.0, 1.0]]))
    assert np.all(np.array([[0.5, 0.5], [1, 1]]) @ A.T <= b + 1e-15)
    assert np.all(np.any(np.array([[0.5, 0.6], [1.1, 1.1]]) @ A.T > b, axis=1))
    A, b = exact.v_to_h(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.2, 0.2]]))
    assert len(A) == 3


@pytest.mark.parametrize("seed", range(12))
def test_cone_edges_equal_the_exact_extreme_rays(seed):
    """The float edge directions of a degenerate vertex's cone are the exact ones (same set
    of unit directions), on cones with more tight rows than the dimension."""
    from stmpc.geometry.cdd_adapter import _cone_edges

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 6))
    k = n + int(rng.integers(1, 5))
    # rows through a common vertex, all with a positive last coordinate: a pointed cone
    A = rng.normal(size=(k, n))
    A[:, -1] = np.abs(A[:, -1]) + 0.5
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    E = _cone_edges(A)
    rays, lines = exact.extreme_rays(exact._integer_rows(-A))
    assert not lines
    R = np.array([[float(x) for x in r] for r in rays], dtype=float).reshape(-1, n)
    R /= np.linalg.norm(R, axis=1, keepdims=True)
    assert E is not None and len(E) == len(R)
    assert np.abs(E[:, None, :] - R[None, :, :]).max(axis=2).min(axis=1).max() < 1e-9
