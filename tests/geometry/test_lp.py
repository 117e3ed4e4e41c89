"""The HiGHS adapter: hand-worked LPs, every status, bound forms, and SciPy's linprog as oracle."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from stmpc.geometry.lp import (
    IncrementalLP,
    maximize_many,
    maximize_many_with_duals,
    solve_lp,
    solve_sparse_lp,
)
from stmpc.geometry.polytope import HPolytope


def test_box_minimum_is_the_lower_corner():
    res = solve_lp([1.0, 2.0], [[1, 0], [0, 1], [-1, 0], [0, -1]], [1, 1, 0, 0])
    assert res.status == "optimal"
    np.testing.assert_allclose(res.x, [0.0, 0.0], atol=1e-12)
    assert res.value == pytest.approx(0.0, abs=1e-12)


def test_triangle_maximum_of_x_plus_y():
    # x, y ≥ 0, x + 2y ≤ 4, 3x + y ≤ 6: max x + y at (8/5, 6/5), value 14/5
    res = solve_lp([-1.0, -1.0], [[1, 2], [3, 1], [-1, 0], [0, -1]], [4, 6, 0, 0])
    assert res.ok
    np.testing.assert_allclose(res.x, [1.6, 1.2], atol=1e-9)
    assert res.value == pytest.approx(-2.8, abs=1e-9)


def test_equality_constraint_and_per_variable_bounds():
    # min x + y with x + y = 3, 0 ≤ x ≤ 2, y free: any split, value 3
    res = solve_lp([1.0, 1.0], None, None, A_eq=[[1, 1]], b_eq=[3], bounds=[(0, 2), (None, None)])
    assert res.ok and res.value == pytest.approx(3.0)
    assert 0 <= res.x[0] <= 2 and res.x.sum() == pytest.approx(3.0)


def test_one_bound_pair_applies_to_every_variable():
    res = solve_lp([-1.0, -1.0, -1.0], None, None, bounds=(0, 1))
    assert res.ok and res.value == pytest.approx(-3.0)


def test_default_bounds_are_free_not_nonnegative():
    res = solve_lp([1.0], [[-1.0]], [5.0])  # x ≥ −5
    assert res.ok and res.x[0] == pytest.approx(-5.0)


def test_infeasible_is_reported_with_infinite_value():
    res = solve_lp([0.0, 0.0], [[1, 0], [-1, 0]], [-1, -1])  # x ≤ −1 and x ≥ 1
    assert res.status == "infeasible" and res.value == np.inf
    assert np.all(np.isnan(res.x))


def test_unbounded_is_reported_with_minus_infinity():
    res = solve_lp([-1.0, 0.0], [[0, 1]], [1])
    assert res.status == "unbounded" and res.value == -np.inf


def test_infeasible_and_unbounded_direction_reads_infeasible():
    # the objective is unbounded on the empty set's "directions": infeasibility must win
    res = solve_lp([-1.0, 0.0], [[0, 1], [0, -1]], [-1, -1])
    assert res.status == "infeasible"


def test_rows_with_infinite_right_hand_side():
    assert solve_lp([1.0], [[1.0], [-1.0]], [np.inf, 2.0]).value == pytest.approx(-2.0)
    assert solve_lp([1.0], [[1.0]], [-np.inf]).status == "infeasible"


def test_bad_data_is_an_error_not_an_answer():
    assert solve_lp([1.0, np.nan], [[1, 0]], [1]).status == "error"
    assert solve_lp([1.0, 1.0], [[1, np.inf]], [1]).status == "error"
    assert solve_lp([1.0, 1.0], [[1, 1e300]], [1e-300]).status == "error"
    assert np.isnan(solve_lp([1.0, np.nan], [[1, 0]], [1]).value)


def test_tiny_matrix_entries_are_a_warning_not_a_refusal():
    # HiGHS drops |a_ij| < 1e-9 with a warning; the LP is still solved
    res = solve_lp([1.0, 1.0], [[-1.0, 1e-12], [0.0, -1.0]], [0.0, 0.0])
    assert res.ok and res.value == pytest.approx(0.0, abs=1e-9)


def test_zero_variables():
    assert solve_lp(np.zeros(0), np.zeros((1, 0)), [1.0]).status == "optimal"
    assert solve_lp(np.zeros(0), np.zeros((1, 0)), [-1.0]).status == "infeasible"


@pytest.mark.parametrize("n", [2, 3, 6])
def test_random_lps_agree_with_scipy(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(30):
        m = 3 * n
        A = rng.normal(size=(m, n))
        b = rng.uniform(0.5, 2.0, size=m)  # the origin is feasible
        c = rng.normal(size=n)
        ours = solve_lp(c, A, b, bounds=(-10, 10))
        ref = linprog(c, A_ub=A, b_ub=b, bounds=(-10, 10), method="highs")
        assert ours.ok and ref.status == 0
        assert ours.value == pytest.approx(ref.fun, abs=1e-8)
        assert np.all(A @ ours.x <= b + 1e-8)


def test_maximize_many_equals_separate_solves():
    rng = np.random.default_rng(7)
    A = rng.normal(size=(12, 3))
    b = rng.uniform(0.5, 2.0, size=12)
    A = np.vstack([A, np.eye(3), -np.eye(3)])
    b = np.concatenate([b, np.full(6, 5.0)])
    D = rng.normal(size=(10, 3))
    values, statuses = maximize_many(A, b, D)
    assert statuses == ("optimal",) * 10
    for d, v in zip(D, values, strict=True):
        assert v == pytest.approx(-solve_lp(-d, A, b).value, abs=1e-9)


def test_maximize_many_statuses_per_direction():
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])  # |x| ≤ 1, y ≤ 1, y unbounded below
    values, statuses = maximize_many(A, np.ones(3), np.array([[1.0, 0.0], [0.0, -1.0], [0, 1.0]]))
    assert statuses == ("optimal", "unbounded", "optimal")
    np.testing.assert_allclose(values, [1.0, np.inf, 1.0])
    values, statuses = maximize_many(np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0]),
                                     np.array([[1.0], [-1.0]]))
    assert statuses == ("infeasible", "infeasible") and np.all(values == -np.inf)


def test_solver_object_keeps_nothing_between_calls():
    first = solve_lp([1.0], [[-1.0]], [1.0])
    solve_lp([-1.0, -1.0], [[1, 1]], [4.0])
    again = solve_lp([1.0], [[-1.0]], [1.0])
    assert first.value == again.value == pytest.approx(-1.0)


def test_maximize_many_stops_at_the_first_exceeded_threshold():
    A = np.vstack([np.eye(3), -np.eye(3)])
    b = np.ones(6)
    D = np.vstack([np.eye(3), [[1.0, 1.0, 1.0]]])
    values, statuses = maximize_many(A, b, D, stop_above=np.array([2.0, 0.5, 2.0, 9.0]))
    assert statuses[:2] == ("optimal", "optimal") and statuses[2:] == ("skipped", "skipped")
    assert values[0] == pytest.approx(1.0) and values[1] == pytest.approx(1.0)


def test_maximize_many_with_duals_gives_farkas_certificates():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(12, 3))
    b = np.ones(12) + np.abs(A).sum(axis=1) * 0.1
    D = rng.normal(size=(5, 3))
    values, X, duals, ok = maximize_many_with_duals(A, b, D)
    assert ok
    assert np.all(duals >= 0.0)
    assert np.allclose(duals @ A, D, atol=1e-7)  # λ A = d
    assert np.allclose(duals @ b, values, atol=1e-7)  # strong duality: λ b = max d·x
    assert np.all(X @ A.T <= b + 1e-7)


def test_incremental_lp_matches_a_fresh_solve_after_rows_are_added():
    c = np.array([-1.0, -2.0])
    model = IncrementalLP(c, np.zeros(2), np.full(2, 10.0))
    model.add_rows(np.array([[1.0, 1.0]]), np.array([4.0]))
    first = model.solve()
    model.add_rows(np.array([[0.0, 1.0]]), np.array([1.0]))
    second = model.solve()
    fresh = solve_lp(c, np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([4.0, 1.0]),
                     bounds=(0.0, 10.0))
    assert first.ok and first.value == pytest.approx(-8.0)
    assert second.ok and second.value == pytest.approx(fresh.value)
    sparse = solve_sparse_lp(c, np.array([[1.0, 1.0], [0.0, 1.0]]), np.full(2, -np.inf),
                             np.array([4.0, 1.0]), np.zeros(2), np.full(2, 10.0))
    assert sparse.ok and sparse.value == pytest.approx(fresh.value)


def test_lps_run_after_another_highs_user_initialised_the_scheduler():
    """HiGHS keeps one thread scheduler per process; the geometry's LPs must run whatever
    thread count another HiGHS object (the user's, a test oracle's) initialised it with."""
    import highspy

    other = highspy.Highs()
    other.setOptionValue("output_flag", False)
    other.setOptionValue("threads", 2)
    other.addVar(0.0, 1.0)
    other.changeColCost(0, 1.0)
    other.run()
    box = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), np.array([1.0, 2.0, 0.0, 0.0]))
    result = solve_lp(np.array([-1.0, -1.0]), box.A, box.b)
    assert result.status == "optimal" and np.isclose(result.value, -3.0)
    model = IncrementalLP(np.array([-1.0, -1.0]), np.zeros(2), np.full(2, 3.0))
    model.add_rows(box.A, box.b)
    assert model.solve().ok


def test_sparse_lp_time_limit_counts_from_this_solve_and_is_restored():
    """HiGHS compares ``time_limit`` with the object's cumulative clock: once the thread's
    solver has run for longer than the limit, a limited solve must still get its own budget
    (it did not: every later limited LP ended at once), and the option is restored."""
    from stmpc.geometry import lp

    h = lp._solver()
    c, A = np.array([1.0, 1.0]), np.array([[-1.0, 0.0], [0.0, -1.0]])
    for _ in range(10_000):  # run the thread's solver until its clock passes the limit
        if h.getRunTime() > 0.2:
            break
        lp.solve_sparse_lp(c, A, np.full(2, -np.inf), np.array([-1.0, -2.0]),
                           np.full(2, -10.0), np.full(2, 10.0))
    assert h.getRunTime() > 0.2
    res = lp.solve_sparse_lp(c, A, np.full(2, -np.inf), np.array([-1.0, -2.0]),
                             np.full(2, -10.0), np.full(2, 10.0), scale=False, time_limit=0.1)
    assert res.ok and np.allclose(res.x, [1.0, 2.0])
    limit = h.getOptionValue("time_limit")
    assert (limit[1] if isinstance(limit, tuple) else limit) == np.inf


def test_sparse_lp_with_dantzig_pricing_has_the_same_optimum_and_restores_the_option():
    from stmpc.geometry import lp

    rng = np.random.default_rng(3)
    A = rng.normal(size=(40, 6))
    b = 1.0 + rng.uniform(size=40)
    c = rng.normal(size=6)
    args = (c, A, np.full(40, -np.inf), b, np.full(6, -50.0), np.full(6, 50.0))
    default = lp.solve_sparse_lp(*args)
    dantzig = lp.solve_sparse_lp(*args, scale=False, dantzig=True)
    assert default.ok and dantzig.ok and np.isclose(default.value, dantzig.value, atol=1e-9)
    pricing = lp._solver().getOptionValue("simplex_dual_edge_weight_strategy")
    assert (pricing[1] if isinstance(pricing, tuple) else pricing) == -1
