"""Failed set operations outside the backend are read the inner way (reach/fault_log.py).

Failures are injected into :mod:`stmpc.geometry.ops` while the feasible sets, the robust first
step and the inward view of the sets are built: nothing may raise, every fault is recorded, and
the sets may only shrink (sampled points of every member lie in the exact sets).
"""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.control.closed_loop import SelfTriggeredController
from stmpc.control.plant import LinearPlant
from stmpc.control.robust_step import InwardSets, RobustStep
from stmpc.control.simulate import simulate
from stmpc.errors import SolverError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.io.cache import load_or_compute
from stmpc.reach import feasible_sets as feasible_sets_module
from stmpc.reach.fault_log import FaultLog
from stmpc.reach.feasible_sets import compute_feasible_sets


def _every(k: int, function, exc=SolverError):
    """``function`` failing on every ``k``-th call."""
    calls = {"n": 0}

    def wrapped(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] % k == 0:
            raise exc("injected")
        return function(*args, **kwargs)

    return wrapped


def _points_of(P, rng, count=40) -> np.ndarray:
    """Points of ``P``: random convex combinations of its vertices."""
    V = ops.vertices(P)
    weights = rng.dirichlet(np.ones(len(V)) * 0.5, size=count)
    return np.vstack([weights @ V, V])


@pytest.fixture(scope="module")
def exact_sets(drone):
    return compute_feasible_sets(drone)


def _assert_inner(faulted, exact, form, rng) -> int:
    checked = 0
    for t in range(form.horizon + 1):
        for indices in form.remaining_sets(t):
            for member in faulted.get(t, indices):
                for x in _points_of(member, rng):
                    assert exact.contains(t, indices, x, margin=-1e-7), (t, sorted(indices), x)
                    checked += 1
    return checked


@pytest.mark.parametrize("name, k, exc", [
    ("has_interior", 5, SolverError),
    ("preimage_robust", 3, ValueError),
    ("remove_redundancy", 2, SolverError),
    ("is_subset", 2, ArithmeticError),
])
def test_a_failing_operation_only_shrinks_the_sets(drone, exact_sets, monkeypatch, name, k, exc):
    monkeypatch.setattr(ops, name, _every(k, getattr(ops, name), exc))
    faulted = compute_feasible_sets(drone)
    assert faulted.faults and all(name not in f or "injected" in f for f in faulted.faults)
    assert faulted.stats["faults"] == len(faulted.faults)
    checked = _assert_inner(faulted, exact_sets, drone.normal_form, np.random.default_rng(3))
    assert checked > 0
    if name == "remove_redundancy":  # a reading that keeps the same sets (without pruning,
        # the member limit may drop members: still inner, not the same)
        for key, members in exact_sets.members.items():
            for x in np.vstack([_points_of(p, np.random.default_rng(4), 10) for p in members]):
                assert faulted.contains(key[0], key[1], x, margin=-1e-7)


def test_bounding_box_failure_keeps_pruning_and_member_limit_sound(drone, exact_sets,
                                                                   monkeypatch):
    monkeypatch.setattr(ops, "bounding_box", _every(1, ops.bounding_box))
    # twelve disjoint squares and one inside the first: without boxes, pruning still runs
    # the exact test, and the member limit keeps five
    squares = [HPolytope.box([3.0 * i, 0.0], [3.0 * i + 1 + 0.1 * i, 1.0]) for i in range(12)]
    squares.append(HPolytope.box([0.2, 0.2], [0.8, 0.8]))
    squares = [HPolytope(p.A, p.b) for p in squares]  # no cached vertices: boxes need LPs
    log = FaultLog()
    pruned = feasible_sets_module.prune_contained(squares, log)
    assert len(pruned) == 12
    kept = feasible_sets_module.keep_largest(pruned, 5, log)
    assert len(kept) == 5 and log.entries


def test_faulted_sets_are_not_cached(drone, monkeypatch, tmp_path):
    monkeypatch.setattr(ops, "has_interior", _every(7, ops.has_interior))
    first = load_or_compute(drone, tmp_path)
    assert first.faults
    assert not list(tmp_path.glob("feasible-*.json"))
    monkeypatch.undo()
    second = load_or_compute(drone, tmp_path)
    assert not second.faults and list(tmp_path.glob("feasible-*.json"))


def test_robust_step_and_inward_view_read_failures_safely(drone, exact_sets, monkeypatch):
    monkeypatch.setattr(ops, "pontryagin_difference",
                        _every(2, ops.pontryagin_difference, ValueError))
    monkeypatch.setattr(ops, "has_interior", _every(2, ops.has_interior))
    robust, inward = RobustStep(drone, exact_sets), InwardSets(exact_sets)
    form = drone.normal_form
    for t in range(form.horizon):
        for indices in form.remaining_sets(t + 1):
            assert len(robust.targets(t + 1, indices)) <= len(exact_sets.get(t + 1, indices))
            assert len(inward.get(t, indices)) <= len(exact_sets.get(t, indices))
    assert robust.faults.entries and inward.faults.entries
    assert all("target dropped" in f for f in robust.faults.drain())
    assert all("member dropped" in f for f in inward.faults.drain())


def test_closed_loop_with_failing_lps_completes_and_records_events(drone, exact_sets,
                                                                   monkeypatch):
    ctl = SelfTriggeredController(drone, K=0.05, T_max=5, feasible_sets=exact_sets)
    monkeypatch.setattr(ops, "pontryagin_difference",
                        _every(3, ops.pontryagin_difference, ValueError))
    from stmpc.geometry import lp
    monkeypatch.setattr(lp, "solve_lp", _every(4, lp.solve_lp))
    from stmpc.control import robust_step
    monkeypatch.setattr(robust_step, "solve_lp", _every(2, robust_step.solve_lp))
    plant = LinearPlant(drone.system, drone.W, "vertex", horizon=drone.normal_form.horizon)
    result = simulate(ctl, plant, seed=11)
    kinds = {e.kind for e in result.events}
    details = " ".join(e.detail for e in result.events if e.kind == "numerical_fallback")
    assert "numerical_fallback" in kinds and "target dropped" in details
    assert result.satisfied  # the plant is on the model and x0 in the sets
