"""The robust first step, the inward reading of the sets and the adversarial plant
(DESIGN.md §3.3, §3.7, §3.9)."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.control.plant import (
    adversarial_disturbance,
    disturbance_vertices,
    sample_disturbances,
)
from stmpc.control.robust_step import InwardSets, RobustStep, satisfies
from stmpc.errors import StmpcError
from stmpc.geometry.polytope import HPolytope
from stmpc.io.cache import load_or_compute
from stmpc.tolerances import (
    GEOMETRY_TOL,
    SAFETY_MARGIN,
    TARGET_MARGIN,
    depth,
    shrink_rows,
)


@pytest.fixture(scope="module")
def drone_sets(drone, tmp_path_factory):
    return load_or_compute(drone, tmp_path_factory.mktemp("robust-step-cache"))


def test_the_margins_are_ordered():
    assert 0 < GEOMETRY_TOL < SAFETY_MARGIN < TARGET_MARGIN


def test_depth_and_shrink_are_distances():
    A = np.array([[3.0, 4.0], [-1.0, 0.0]])
    b = np.array([5.0, 0.0])
    assert depth(A, b, np.array([0.0, 0.0])) == pytest.approx(0.0)
    assert depth(A, b, np.array([0.5, 0.0])) == pytest.approx(min((5 - 1.5) / 5, 0.5))
    assert depth(A, b, np.array([2.0, 0.0])) < 0
    np.testing.assert_allclose(shrink_rows(A, b, 0.1), [4.5, -0.1])
    assert depth(np.zeros((0, 2)), np.zeros(0), np.zeros(2)) == np.inf


def test_inward_membership_rejects_the_boundary(drone, drone_sets):
    """At T the set for the pending U' is z ∈ [13, 15] (its witness region): the boundary
    z = 15 is in the set but not SAFETY_MARGIN inside it."""
    on_edge = np.array([15.0, 0.0])
    assert drone_sets.contains(20, frozenset({2}), on_edge, margin=0.0)
    assert not drone_sets.contains(20, frozenset({2}), on_edge)
    assert drone_sets.contains(20, frozenset({2}), on_edge - [2 * SAFETY_MARGIN, 0.0])
    inward = InwardSets(drone_sets)
    for S, inner in zip(drone_sets.get(20, frozenset({2})), inward.get(20, frozenset({2})),
                        strict=True):
        np.testing.assert_allclose(inner.b, shrink_rows(S.A, S.b, SAFETY_MARGIN))
        assert inner.vertices is not None  # computed once, reused by every cover test


def test_deepest_step_inside_and_outside_the_sets(drone, drone_sets):
    robust = RobustStep(drone, drone_sets)
    all_indices = drone.normal_form.all_indices
    inside = robust.deepest(0, drone.x0, drone.normal_form.update(all_indices, drone.x0, 0))
    assert inside.u is not None and inside.depth >= 0
    lo, hi = -2.5, 2.5
    assert lo - 1e-9 <= inside.u[0] <= hi + 1e-9
    nxt = drone.normal_form.update(all_indices, drone.x0, 0)
    rows = robust.choices(0, drone.x0, nxt, margin=0.0)
    assert satisfies(inside.u, rows)
    far = np.array([90.0, 4.0])  # far above every region: no input reaches the next set
    outside = robust.deepest(0, far, drone.normal_form.update(all_indices, far, 0))
    assert outside.depth < 0


def test_robust_choices_are_tightened(drone, drone_sets):
    robust = RobustStep(drone, drone_sets)
    nxt = drone.normal_form.all_indices
    loose = robust.choices(0, drone.x0, nxt, margin=0.0)
    tight = robust.choices(0, drone.x0, nxt)
    targets = robust.targets(1, nxt)
    assert len(loose) == len(tight) == len(targets) > 0
    for (G0, g0), (G1, g1), S in zip(loose, tight, targets, strict=True):
        np.testing.assert_array_equal(G0, G1)
        np.testing.assert_allclose(g0 - g1, TARGET_MARGIN * np.linalg.norm(S.A, axis=1))


def test_box_vertices_and_adversarial_choice():
    W = HPolytope.box(np.array([-1.0, -2.0]), np.array([1.0, 2.0]))
    V = disturbance_vertices(W)
    assert V.shape == (4, 2) and {tuple(v) for v in V} == {(-1, -2), (1, -2), (-1, 2), (1, 2)}
    # the smallest depth wins; robustness only breaks ties
    pick = adversarial_disturbance(V, lambda w: -w[:, 0], lambda w: w[:, 1])
    assert pick[0] == 1 and pick[1] == -2
    pick = adversarial_disturbance(V, lambda w: np.zeros(len(w)), lambda w: -w[:, 0] - w[:, 1])
    np.testing.assert_array_equal(pick, [1, 2])
    with pytest.raises(StmpcError, match="step by step"):
        sample_disturbances(W, "adversarial", 3, np.random.default_rng(0))


def test_adversarial_runs_are_deterministic_and_in_W(drone, drone_sets):
    controller = SelfTriggeredController(drone, feasible_sets=drone_sets)
    first = controller.run(RunOptions("adversarial", 0))
    second = controller.run(RunOptions("adversarial", 7))
    np.testing.assert_array_equal(first.states, second.states)
    assert np.all(np.abs(first.disturbances) == 0.05)  # a vertex of W at every step
    assert first.satisfied and first.robustness >= 0


def test_run_from_another_initial_state(drone, drone_sets):
    controller = SelfTriggeredController(drone, feasible_sets=drone_sets)
    run = controller.run(RunOptions("zero", 0, x0=(7.0, 0.5)))
    np.testing.assert_array_equal(run.states[0], [7.0, 0.5])
    with pytest.raises(StmpcError, match="must be 2 finite numbers"):
        controller.run(RunOptions("zero", 0, x0=(7.0,)))
