"""Condensed dynamics: prediction matrices, hard rows, boxes and interval arithmetic."""

from __future__ import annotations

import itertools

import numpy as np

from stmpc.geometry.polytope import HPolytope
from stmpc.planning.condensed import bounding_box, condense, row_range
from stmpc.problem.system import LinearSystem


def random_system(rng: np.random.Generator, n: int, m: int) -> LinearSystem:
    return LinearSystem(rng.normal(size=(n, n)), rng.normal(size=(n, m)),
                        tuple(f"x{i}" for i in range(n)), tuple(f"u{i}" for i in range(m)))


def test_states_are_the_rollout_of_the_inputs():
    rng = np.random.default_rng(0)
    for n, m, t in ((1, 1, 0), (2, 1, 3), (3, 2, 1)):
        sys = random_system(rng, n, m)
        X = HPolytope.box(-np.ones(n), np.ones(n))
        U = HPolytope.box(-np.ones(m), np.ones(m))
        dyn = condense(sys, X, U, t, 6)
        x = rng.normal(size=n)
        u = rng.normal(size=(6 - t) * m)
        expected = sys.simulate(x, u.reshape(-1, m))
        np.testing.assert_allclose(dyn.states(x, u), expected, rtol=1e-12, atol=1e-12)


def test_hard_rows_say_states_in_X_and_inputs_in_U():
    rng = np.random.default_rng(1)
    sys = random_system(rng, 2, 2)
    X = HPolytope(np.array([[1.0, 2.0], [-1.0, 0.5], [0.0, -1.0]]), np.array([3.0, 2.0, 4.0]))
    U = HPolytope(np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]), np.ones(4))
    dyn = condense(sys, X, U, 2, 5)
    assert not dyn.u_is_box
    x = np.array([0.1, -0.2])
    for _ in range(200):
        u = rng.uniform(-1.2, 1.2, size=dyn.n_inputs)
        states = dyn.states(x, u)
        inside = bool(np.all(X.contains(states[1:])) and np.all(U.contains(u.reshape(-1, 2))))
        rows_hold = bool(np.all(dyn.hard_A @ u <= dyn.hard_P @ x + dyn.hard_c + 1e-12))
        assert inside == rows_hold


def test_box_U_becomes_simple_bounds_only():
    sys = LinearSystem(np.eye(1), np.ones((1, 1)), ("z",), ("u",))
    dyn = condense(sys, HPolytope.box([0.0], [10.0]), HPolytope.box([-2.0], [3.0]), 0, 4)
    assert dyn.u_is_box
    np.testing.assert_array_equal(dyn.u_lower, [-2.0] * 4)
    np.testing.assert_array_equal(dyn.u_upper, [3.0] * 4)
    assert dyn.hard_A.shape == (8, 4)  # X rows only: 2 per instant


def test_last_instant_has_no_inputs():
    sys = LinearSystem(np.eye(2), np.ones((2, 1)), ("a", "b"), ("u",))
    dyn = condense(sys, HPolytope.box([0, 0], [1, 1]), HPolytope.box([-1], [1]), 5, 5)
    assert dyn.steps == 0 and dyn.n_inputs == 0 and dyn.hard_A.shape == (0, 0)
    np.testing.assert_array_equal(dyn.states(np.array([0.5, 0.2]), np.zeros(0)), [[0.5, 0.2]])


def test_bounding_box_of_a_diamond_and_of_a_box():
    diamond = HPolytope(np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]),
                        np.full(4, 1.5))
    lo, hi = bounding_box(diamond)
    np.testing.assert_allclose(lo, [-1.5, -1.5], atol=1e-9)
    np.testing.assert_allclose(hi, [1.5, 1.5], atol=1e-9)
    lo, hi = bounding_box(HPolytope(np.array([[2.0], [-4.0]]), np.array([3.0, 2.0])))
    np.testing.assert_array_equal(lo, [-0.5])
    np.testing.assert_array_equal(hi, [1.5])


def test_row_range_is_the_range_over_the_box_corners():
    rng = np.random.default_rng(2)
    rows = rng.normal(size=(5, 3))
    rows[0, 1] = 0.0
    lo, hi = -rng.uniform(0, 2, 3), rng.uniform(0, 2, 3)
    corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    values = corners @ rows.T
    r_min, r_max = row_range(rows, lo, hi)
    np.testing.assert_allclose(r_min, values.min(axis=0), rtol=1e-12)
    np.testing.assert_allclose(r_max, values.max(axis=0), rtol=1e-12)
    # a zero coefficient never meets an infinite bound
    r_min, r_max = row_range(np.array([[0.0, 1.0]]), np.array([-np.inf, 0.0]),
                             np.array([np.inf, 2.0]))
    assert (r_min[0], r_max[0]) == (0.0, 2.0)
