"""Region difference and the exact cover test, against sampling, in both approximation directions.

``is_covered`` must never say ``True`` for a set that pokes out of the union by a sliver of
positive measure, and must say ``True`` for a set covered only jointly by several members.
"""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import random_polytope, sample_box, sample_in

from stmpc.geometry import cover, ops
from stmpc.geometry.polytope import HPolytope

UNIT = HPolytope.box([0, 0], [1, 1])


def box(lo, hi) -> HPolytope:
    return HPolytope.box(np.asarray(lo, float), np.asarray(hi, float))


def strictly_inside(P: HPolytope, X: np.ndarray, margin: float) -> np.ndarray:
    A = P.A / np.linalg.norm(P.A, axis=1, keepdims=True)
    b = P.b / np.linalg.norm(P.A, axis=1)
    return np.all(X @ A.T < b - margin, axis=1)


def check_difference(P, union, pieces, X, margin=1e-6):
    """Pieces ⊆ P, pieces avoid every member's interior, and P ⊆ pieces ∪ members (samples)."""
    inP = ops.contains_point(P, X, tol=0.0)
    in_union = np.zeros(len(X), dtype=bool)
    for Q in union:
        in_union |= ops.contains_point(Q, X, tol=0.0)
    in_pieces = np.zeros(len(X), dtype=bool)
    for R in pieces:
        assert ops.has_interior(R)
        in_pieces |= ops.contains_point(R, X, tol=0.0)
        inside_R = strictly_inside(R, X, margin)
        assert not np.any(inside_R & ~inP)
        for Q in union:
            assert not np.any(inside_R & strictly_inside(Q, X, margin))
    assert np.all(in_pieces | in_union | ~inP)


# ----------------------------------------------------------------------------- difference


def test_difference_of_two_squares_is_an_l_shape():
    pieces = cover.difference(UNIT, box([0.5, 0.5], [2, 2]))
    area = sum(np.prod(np.subtract(*ops.bounding_box(R)[::-1])) for R in pieces)
    assert area == pytest.approx(0.75)
    check_difference(UNIT, [box([0.5, 0.5], [2, 2])], pieces,
                     np.random.default_rng(0).uniform(-0.5, 1.5, size=(4000, 2)))
    for i, R in enumerate(pieces):  # the pieces overlap only on boundaries
        for S in pieces[i + 1:]:
            assert not ops.has_interior(ops.intersection(R, S))


def test_difference_trivial_cases():
    assert cover.difference(UNIT, box([-1, -1], [2, 2])) == []
    far = cover.difference(UNIT, box([3, 3], [4, 4]))
    assert len(far) == 1 and ops.is_subset(UNIT, far[0]) and ops.is_subset(far[0], UNIT)
    touching = cover.difference(UNIT, box([1, 0], [2, 1]))  # shares the edge x = 1
    assert len(touching) == 1 and ops.is_subset(UNIT, touching[0])
    assert cover.difference(box([0, 0], [1, 0]), UNIT) == []  # no interior, no pieces
    # a diagonal square not separated by any of UNIT's facets, yet disjoint from it
    diamond = ops.from_vertices(np.array([[1.2, 1.2], [2.0, 0.6], [2.6, 1.4], [1.8, 2.0]]))
    assert len(cover.difference(UNIT, diamond)) == 1


def test_difference_hole_in_the_middle():
    pieces = cover.difference(UNIT, box([0.4, 0.4], [0.6, 0.6]))
    area = sum(abs(np.prod(np.subtract(*ops.bounding_box(R)[::-1]))) for R in pieces)
    assert area == pytest.approx(1 - 0.04)
    check_difference(UNIT, [box([0.4, 0.4], [0.6, 0.6])], pieces,
                     np.random.default_rng(1).uniform(-0.2, 1.2, size=(4000, 2)))


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_difference_random_against_sampling(n):
    rng = np.random.default_rng(50 + n)
    for _ in range(4):
        P, centre, half = random_polytope(rng, n)
        Q = random_polytope(rng, n, scale=0.8)[0]
        shift = centre + 0.8 * rng.uniform(-1, 1, n) - ops.chebyshev_ball(Q)[0]
        Q = HPolytope(Q.A, Q.b + Q.A @ shift)
        pieces = cover.difference(P, Q)
        check_difference(P, [Q], pieces, sample_box(rng, centre, 1.2 * half, 4000))


# ----------------------------------------------------------------------------- is_covered


THREE = [box([0, 0], [0.6, 1]), box([0.5, 0], [1, 0.6]), box([0.4, 0.5], [1, 1])]


def test_covered_jointly_by_three_members_none_containing_it():
    assert not any(ops.is_subset(UNIT, Q) for Q in THREE)
    assert cover.is_covered(UNIT, THREE)


def test_sliver_poking_out_is_not_covered():
    # the uncovered sliver [0.999, 1] × [0.45, 0.55] touches no vertex and misses the centre
    members = [box([0, 0], [0.6, 1]), box([0.5, 0], [1, 0.45]), box([0.5, 0.55], [1, 1]),
               box([0.5, 0.4], [0.999, 0.6])]
    assert not cover.is_covered(UNIT, members)
    members[-1] = box([0.5, 0.4], [1, 0.6])
    assert cover.is_covered(UNIT, members)


def test_interior_hole_is_not_covered():
    ring = [box([0, 0], [0.5, 1]), box([0.501, 0], [1, 1]), box([0.5, 0], [0.501, 0.5]),
            box([0.5, 0.501], [0.501, 1])]
    assert not cover.is_covered(UNIT, ring)
    assert cover.is_covered(UNIT, ring + [box([0.49, 0.49], [0.51, 0.51])])


def test_members_meeting_on_a_seam_cover():
    assert cover.is_covered(UNIT, [box([0, 0], [0.5, 1]), box([0.5, 0], [1, 1])])
    # a seam gap of 1e-4 is positive measure
    assert not cover.is_covered(UNIT, [box([0, 0], [0.5, 1]), box([0.5001, 0], [1, 1])])


def test_poking_out_within_tolerance_is_covered_beyond_is_not():
    assert cover.is_covered(box([0, 0], [1 + 1e-12, 1]), THREE)
    assert not cover.is_covered(box([0, 0], [1 + 1e-6, 1]), THREE)


def test_cover_degenerate_sets():
    assert cover.is_covered(HPolytope.empty(2), [])
    assert not cover.is_covered(UNIT, [])
    assert cover.is_covered(box([0.3, 0.3], [0.3, 0.3]), THREE)  # a point inside
    assert cover.is_covered(box([1, 1], [1, 1]), THREE)  # a corner point
    assert not cover.is_covered(box([1.1, 1], [1.1, 1]), THREE)
    # a segment is judged inside its own line: covered jointly, or not because of a gap
    seg = box([0, 0.55], [1, 0.55])
    assert cover.is_covered(seg, [box([0, 0], [0.5, 1]), box([0.5, 0.5], [1, 0.6])])
    assert not cover.is_covered(seg, [box([0, 0], [0.5, 1]), box([0.51, 0.5], [1, 0.6])])
    # a segment lying on a member's edge is covered by that edge
    assert cover.is_covered(box([0, 1], [1, 1]), [UNIT])
    # unbounded members are allowed
    half = HPolytope(np.array([[1.0, 0.0]]), np.array([0.5]))
    assert cover.is_covered(UNIT, [half, box([0.5, 0], [1, 1])])
    assert not cover.is_covered(UNIT, [half, box([0.5, 0], [1, 0.9])])


def test_cover_in_3d_with_a_sliver():
    cube = HPolytope.box(np.zeros(3), np.ones(3))
    halves = [HPolytope.box([0, 0, 0], [0.5, 1, 1]), HPolytope.box([0.5, 0, 0], [1, 1, 0.7]),
              HPolytope.box([0.5, 0, 0.7], [1, 0.6, 1]), HPolytope.box([0.5, 0.6, 0.7], [1, 1, 1])]
    assert cover.is_covered(cube, halves)
    halves[-1] = HPolytope.box([0.5, 0.6, 0.7], [1, 0.9999, 1])
    assert not cover.is_covered(cube, halves)


def _grid_members(rng, centre, half, n):
    """Boxes of a 2ⁿ grid over ``centre ± half``, each grown by a random margin, each cut by a
    random halfspace that keeps its own cell (so members are not boxes)."""
    members = []
    for corner in np.ndindex(*(2,) * n):
        lo = centre - half + half * np.array(corner)
        hi = lo + half
        grow = rng.uniform(0.02, 0.2, size=(2, n))
        cell = HPolytope.box(lo - grow[0], hi + grow[1])
        a = rng.normal(size=n)
        a /= np.linalg.norm(a)
        reach = a @ ((lo + hi) / 2) + np.abs(a) @ ((hi - lo) / 2)  # the cell stays inside
        members.append(HPolytope(np.vstack([cell.A, a]), np.append(cell.b, reach + 0.01)))
    return members


@pytest.mark.parametrize("n", [1, 2, 3])
def test_is_covered_random_against_sampling(n):
    """``True`` ⇒ no sample of P outside every member; ``False`` ⇒ pieces of P minus ∪ remain,
    away from every member. Grids that cover P, then the same grids with one member shrunk."""
    rng = np.random.default_rng(70 + n)
    answers = []
    for case in range(8):
        P, centre, half = random_polytope(rng, n, scale=0.6)
        union = _grid_members(rng, centre, half, n)
        if case % 2:  # pull one member back from P's centre by a random amount
            j = int(rng.integers(len(union)))
            Q = union[j]
            union[j] = HPolytope(Q.A, Q.b - rng.uniform(0.05, 0.4))
        covered = cover.is_covered(P, union)
        answers.append(covered)
        X = sample_in(rng, P, centre, half, 3000)
        outside_all = np.ones(len(X), dtype=bool)
        for Q in union:
            outside_all &= ~ops.contains_point(Q, X, tol=1e-7)
        rest = cover.union_difference(P, union)
        if covered:
            assert not outside_all.any()
            assert rest == []
        else:
            assert rest, "not covered, so some piece of P must remain"
            centres = np.array([R.vertices.mean(axis=0) for R in rest])
            for Q in union:
                assert not np.any(strictly_inside(Q, centres, 1e-9))
        check_difference(P, union, rest, X)
    assert any(answers) and not all(answers)
    assert all(answers[0::2])  # the full grids cover P


def test_union_difference_pieces_cover_the_rest():
    rng = np.random.default_rng(3)
    pieces = cover.union_difference(UNIT, THREE[:2])
    check_difference(UNIT, THREE[:2], pieces, rng.uniform(-0.2, 1.2, size=(4000, 2)))
    assert cover.union_difference(UNIT, THREE) == []
