"""The inner approximation with a size knob (:mod:`stmpc.geometry.approx`): direction checked by
sampling, and an outer result is caught."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import random_polytope, sample_in

from stmpc.geometry import approx, ops
from stmpc.geometry.polytope import HPolytope


def _round_polytope(rng, n, m):
    """Many facets: tangent planes of a ball at random points (a polytope near the ball)."""
    N = rng.normal(size=(m, n))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    return HPolytope(N, np.ones(m))


@pytest.mark.parametrize("n,m,k", [(2, 60, 8), (3, 120, 16), (4, 300, 32), (5, 200, 40)])
def test_inner_reduce_is_inside_and_small(n, m, k):
    rng = np.random.default_rng(n)
    P = _round_polytope(rng, n, m)
    red = approx.inner_reduce(P, k)
    Q = red.polytope
    assert Q.n_constraints <= k + 2 * n
    assert 0.5 < red.shrink < 1.0
    assert ops.is_subset(Q, P)
    # sampled points of Q lie in P (inner), and Q is not a tiny set
    pts = sample_in(rng, Q, np.zeros(n), 1.0, 2000)
    assert len(pts) > 100
    assert np.all(P.contains(pts, 1e-9))


def test_an_outer_result_would_be_caught():
    rng = np.random.default_rng(0)
    P = _round_polytope(rng, 3, 120)
    Q = approx.inner_reduce(P, 16).polytope
    grown = HPolytope(Q.A, Q.b * 1.05)  # a slightly outer set: the check must see it
    pts = sample_in(rng, grown, np.zeros(3), 1.2, 4000)
    assert not np.all(P.contains(pts, 1e-9))
    assert not ops.is_subset(grown, P)


def test_small_polytopes_are_returned_unchanged():
    rng = np.random.default_rng(1)
    P, _, _ = random_polytope(rng, 3, m=6)
    red = approx.inner_reduce(P, 64)
    assert red.polytope is P and red.shrink == 1.0
