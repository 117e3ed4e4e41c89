"""The cone bounds of stmpc.planning.vertex_cone and the lazy rows of the HiGHS node LPs:
every bound is at most the child's true optimum (the LP solved by HiGHS), ``+∞`` only for
infeasible children, and the L1 branch and bound gives the same optimum with and without
them; a deliberately inflated bound is caught by the same checks."""

from __future__ import annotations

import numpy as np
import pytest
from brute_force import draw_instance
from plan_checks import rel_close
from random_problems import random_scenario

import stmpc.planning.l1_bnb as l1_bnb
import stmpc.planning.planner as planner_module
from stmpc.planning import PlannerSettings, plan
from stmpc.planning.highs_adapter import RowSwitchedLP
from stmpc.planning.vertex_cone import VertexCone, _knapsack, _knapsacks
from stmpc.problem.cost import L1InputCost


def _random_lp(rng: np.random.Generator, n: int, R: int):
    """``(c, A, lower, upper)``: a bounded LP with ``R`` random switchable rows."""
    c = rng.uniform(0.1, 2.0, size=n)
    A = rng.normal(size=(R, n))
    lower = -rng.uniform(0.5, 2.0, size=n)
    upper = rng.uniform(0.5, 2.0, size=n)
    return c, A, lower, upper


def _lp(c, A, lower, upper, lazy):
    n = c.shape[0]
    return RowSwitchedLP(c, A, lower, upper, np.zeros((0, n)), np.zeros(0), n, lazy)


def test_the_knapsacks_side_by_side_equal_one_at_a_time():
    rng = np.random.default_rng(3)
    n, k = 9, 40
    d = rng.uniform(0.0, 2.0, size=n)
    d[0] = 0.0
    reach = rng.uniform(0.1, 1.5, size=n)
    reach[rng.random(n) < 0.3] = np.inf
    g = rng.normal(size=(k, n))
    g[:5, 3:] = 0.0  # few items: some rows out of reach
    reach_finite = reach.copy()
    reach_finite[np.isinf(reach_finite)] = 1.0
    delta = rng.uniform(0.01, 3.0, size=k)
    for r_vec in (reach, reach_finite):
        many = _knapsacks(d, g, r_vec, delta)
        one = np.array([_knapsack(d, g[i], r_vec, delta[i]) for i in range(k)])
        assert np.array_equal(np.isinf(many), np.isinf(one))
        fin = np.isfinite(one)
        np.testing.assert_allclose(many[fin], one[fin], rtol=1e-12, atol=1e-12)
    assert np.isinf(one).any() and np.isfinite(one).any()


@pytest.mark.parametrize("seed", range(4))
def test_cone_penalties_never_exceed_the_childs_increase(seed):
    """Random parents (rows switched on at random) and children (one more row, or two):
    ``v + p ≤ v_child`` whenever the child is feasible, ``p = +∞`` only when it is not, and
    ``p > 0`` for some children (a bound that can be wrong)."""
    rng = np.random.default_rng(100 + seed)
    n, R = 8, 24
    c, A, lower, upper = _random_lp(rng, n, R)
    b = rng.normal(scale=0.8, size=R)
    parent_lp = _lp(c, A, lower, upper, lazy=True)
    child_lp = _lp(c, A, lower, upper, lazy=False)
    positive = 0
    for _ in range(25):
        on = rng.random(R) < 0.3
        row_upper = np.where(on, b, np.inf)
        parent = parent_lp.solve(row_upper)
        if parent.status != 1:
            continue
        cone = parent_lp.cone(parent.u, row_upper, parent_lp.basis())
        if cone is None:
            continue
        assert isinstance(cone, VertexCone)
        for _ in range(6):
            extra = rng.choice(np.flatnonzero(~on), size=int(rng.integers(1, 3)), replace=False)
            p = cone.penalty(A[extra], b[extra])
            child_upper = row_upper.copy()
            child_upper[extra] = b[extra]
            child = child_lp.solve(child_upper)
            if child.status == 1:
                assert p < np.inf
                assert parent.value + p <= child.value + 1e-7 * max(1.0, abs(child.value))
            positive += 0 < p < np.inf
    assert positive > 10


def test_a_row_beyond_a_columns_range_is_infeasible_in_the_cone():
    """``min 2z`` over ``0 ≤ z ≤ 1``: at ``z = 0``, ``z ≥ 0.5`` costs 1 and ``z ≥ 2`` is out
    of reach (the column's range is the cone's only move)."""
    lp = _lp(np.array([2.0]), np.zeros((0, 1)), np.zeros(1), np.ones(1), lazy=False)
    sol = lp.solve(np.zeros(0))
    cone = lp.cone(sol.u, np.zeros(0), lp.basis())
    assert cone.penalty(np.array([[-1.0]]), np.array([-0.5])) == pytest.approx(1.0)
    assert cone.penalty(np.array([[-1.0]]), np.array([-2.0])) == np.inf
    assert cone.penalty(np.array([[1.0]]), np.array([0.5])) == 0.0  # already holds


@pytest.mark.parametrize("seed", range(3))
def test_lazy_rows_give_the_same_lps(seed):
    """The lazy HiGHS model (rows enter once violated) against the one with every row."""
    rng = np.random.default_rng(200 + seed)
    c, A, lower, upper = _random_lp(rng, 7, 40)
    b = rng.normal(loc=-0.8, scale=0.8, size=40)
    b[30:] = 50.0  # ten rows on at every solve that the box never lets bind
    lazy, full = _lp(c, A, lower, upper, True), _lp(c, A, lower, upper, False)
    statuses = set()
    for _ in range(40):
        row_upper = np.where((rng.random(40) < rng.uniform(0.05, 0.7)) | (np.arange(40) >= 30),
                             b, np.inf)
        x, y = lazy.solve(row_upper), full.solve(row_upper)
        assert x.status == y.status
        statuses.add(x.status)
        if x.status == 1:
            assert x.value == pytest.approx(y.value, rel=1e-8, abs=1e-10)
            assert np.all(A @ x.u - row_upper <= 1e-8)
    assert statuses == {1, -1}
    assert not np.isin(np.arange(30, 40), lazy._admitted).any()  # never entered


def _l1_problem(seed: int):
    def make(rng: np.random.Generator):
        return random_scenario(rng, max_parts=6, cost=L1InputCost())

    return draw_instance(np.random.default_rng(30_000 + seed), make, 1500, True)


def _check_l1(seed: int) -> None:
    """bnb with the cone bounds, bnb without them and the brute force agree."""
    sc, t, indices, K, oracle = _l1_problem(seed)
    seen = []
    original = planner_module.solve_l1_bnb

    def both(inst, weights, **kw):
        out = original(inst, weights, **kw)
        plain = original(inst, weights, penalties=False, **kw)
        seen.append((out, plain))
        return out

    planner_module.solve_l1_bnb = both
    try:
        res = plan(sc, t, sc.x0, indices, K, settings=PlannerSettings(solver="bnb"))
    finally:
        planner_module.solve_l1_bnb = original
    assert res.status == "optimal"
    assert rel_close(res.cost, oracle.cost, rel=1e-6, abs_=1e-8), (res.cost, oracle.cost)
    for out, plain in seen:
        assert out.status == plain.status
        if out.status == "optimal":
            assert rel_close(out.value, plain.value, rel=1e-6, abs_=1e-8)


@pytest.mark.parametrize("seed", range(6))
def test_l1_bnb_with_cone_bounds_is_exact(seed):
    _check_l1(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6, 120))
def test_l1_bnb_with_cone_bounds_is_exact_on_many_problems(seed):
    _check_l1(seed)


def test_an_inflated_bound_is_caught(monkeypatch):
    """Penalties inflated (×30 + 0.5) prune children that hold the optimum: on some of the
    problems of the tests above (and the next few) the L1 search then misses the brute
    force's optimum."""
    true_penalties = VertexCone.penalties

    def inflated(self, rows, rhs):
        p = true_penalties(self, rows, rhs)
        return np.where(p > 0, 30.0 * p + 0.5, p)

    monkeypatch.setattr(VertexCone, "penalties", inflated)
    missed = 0
    for seed in range(20):
        sc, t, indices, K, oracle = _l1_problem(seed)
        l1_bnb._WORKSPACES.clear()
        res = plan(sc, t, sc.x0, indices, K, settings=PlannerSettings(solver="bnb"))
        missed += res.status != "optimal" or not rel_close(res.cost, oracle.cost, rel=1e-6,
                                                            abs_=1e-8)
    assert missed > 0
