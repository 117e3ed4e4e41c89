"""The DAQP LPs used for pruning and boxes agree with HiGHS; a failed DAQP solve falls back."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_oracle import random_polytope

from stmpc.geometry import dense_lp, ops
from stmpc.geometry.lp import maximize_many
from stmpc.geometry.polytope import HPolytope


@pytest.mark.parametrize("n", [3, 6, 8])
def test_dense_maxima_equal_highs(n):
    rng = np.random.default_rng(n)
    P, _, _ = random_polytope(rng, n, m=6 * n)
    D = rng.normal(size=(40, n))
    values, X, ok = dense_lp.maximize_dense(P.A, P.b, D)
    ref, statuses = maximize_many(P.A, P.b, D)
    assert ok.all() and all(s == "optimal" for s in statuses)
    assert np.allclose(values, ref, atol=1e-7)
    assert np.all(X @ P.A.T <= P.b + 1e-7)  # the maximisers are points of P


def test_dense_stop_above_stops_at_the_first_optimum_above():
    box = HPolytope.box(np.zeros(4), np.ones(4))
    D = np.eye(4)
    values, _, ok = dense_lp.maximize_dense(box.A, box.b, D, stop_above=np.array([2, 0.5, 0, 0]))
    assert ok.tolist() == [True, True, False, False] and np.isnan(values[2:]).all()


@pytest.mark.parametrize("seed", range(3))
def test_dense_subset_equals_the_exact_one(seed):
    rng = np.random.default_rng(30 + seed)
    P, centre, _ = random_polytope(rng, 6, m=30)
    cut = HPolytope(-P.A[:1], -(P.A[0] @ centre) * np.ones(1))
    half = ops.intersection(P, cut)
    looser = HPolytope(P.A, P.b + 0.1)
    for inner, outer in [(half, P), (P, half), (P, looser), (looser, P)]:
        assert ops.is_subset(inner, outer, dense=True) == ops.is_subset(inner, outer)


def test_a_failed_dense_solve_falls_back_to_highs(monkeypatch):
    rng = np.random.default_rng(4)
    P, _, _ = random_polytope(rng, 6, m=30)
    looser = HPolytope(P.A, P.b + 0.1)

    def failing(A, b, D, stop_above=None):
        k, n = np.atleast_2d(D).shape
        return np.full(k, np.nan), np.full((k, n), np.nan), np.zeros(k, dtype=bool)

    monkeypatch.setattr(dense_lp, "maximize_dense", failing)
    assert ops.is_subset(P, looser, dense=True)
    assert not ops.is_subset(looser, P, dense=True)


@pytest.mark.parametrize("n", [3, 6, 8])
def test_support_bounds_are_upper_bounds_and_tight(n):
    """Weak-duality bounds from DAQP's multipliers: never below the true maximum (HiGHS), and
    within 1e-7 of it; the redundancy certificate relies on the first."""
    rng = np.random.default_rng(10 + n)
    P, centre, _ = random_polytope(rng, n, m=6 * n)
    D = rng.normal(size=(40, n))
    radius = np.abs(centre) + 1e3
    bounds, ok = dense_lp.support_bounds(P.A, P.b, D, radius)
    ref, _ = maximize_many(P.A, P.b, D)
    assert ok.mean() > 0.9
    assert np.all(bounds[ok] >= ref[ok] - 1e-9)
    assert np.all(bounds[ok] <= ref[ok] + 1e-7)
    assert np.all(np.isinf(bounds[~ok]))


def test_a_support_bound_below_the_maximum_would_drop_a_facet(monkeypatch):
    """If the bounds were below the maxima, proposed rows that are facets would be dropped
    and the set would grow: the certificate is what keeps them."""
    from stmpc.geometry import redundancy

    rng = np.random.default_rng(5)
    P, centre, _ = random_polytope(rng, 6, m=30)
    P = HPolytope(np.vstack([P.A, P.A[:3]]), np.concatenate([P.b, P.b[:3] + 0.5]))
    honest = ops.remove_redundancy(P, method="lp")

    def too_small(A, b, D, radius):
        k = np.atleast_2d(D).shape[0]
        return np.full(k, -1e9), np.ones(k, dtype=bool)

    monkeypatch.setattr(dense_lp, "support_bounds", too_small)
    monkeypatch.setattr(redundancy.minrep, "proposed_redundant",
                        lambda A, b: np.arange(len(b)) % 2 == 0)  # proposes facets too
    wrong = ops.remove_redundancy(P, method="lp")
    assert wrong.n_constraints < honest.n_constraints  # facets lost: the set grew
