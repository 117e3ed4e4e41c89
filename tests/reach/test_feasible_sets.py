"""Robust feasible sets (DESIGN.md §3.1): structure, cache, and the inner-approximation
direction checked by rollouts of the sets' own one-step controller (DESIGN.md §6)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stmpc.control.plant import sample_disturbances
from stmpc.geometry import ops
from stmpc.io.cache import load_or_compute
from stmpc.reach.feasible_sets import FeasibleSets
from stmpc.reach.set_controller import one_step_input
from stmpc.semantics.robustness import remaining_robustness


@pytest.fixture(scope="module")
def drone_sets(drone, tmp_path_factory):
    return load_or_compute(drone, tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="module")
def planar_sets(planar, tmp_path_factory):
    return load_or_compute(planar, tmp_path_factory.mktemp("cache"))


def test_drone_sets_cover_every_occurring_remaining_set(drone, drone_sets):
    form = drone.normal_form
    assert drone_sets.contains(0, form.all_indices, drone.x0)
    for t in range(form.horizon + 1):
        for indices in form.remaining_sets(t):
            members = drone_sets.get(t, indices)
            for member in members:
                assert ops.has_interior(member)
    # Nothing is left to do with I = ∅: every state of X is feasible then (T ≥ b_i).
    assert drone_sets.contains(20, frozenset(), np.array([50.0, 0.0]))
    # At T with {2} pending, only the witness region z ∈ [13, 15] is feasible.
    assert drone_sets.contains(20, frozenset({2}), np.array([14.0, 0.0]))
    assert not drone_sets.contains(20, frozenset({2}), np.array([12.0, 0.0]))
    assert not drone_sets.contains(20, frozenset({2}), np.array([16.0, 0.0]))


def test_cache_round_trip_and_corruption(drone, drone_sets, tmp_path):
    first = load_or_compute(drone, tmp_path)
    assert not first.from_cache
    second = load_or_compute(drone, tmp_path)
    assert second.from_cache and second.n_polytopes == first.n_polytopes
    for key, members in first.members.items():
        for p, q in zip(members, second.get(*key), strict=True):
            np.testing.assert_array_equal(p.A, q.A)
            np.testing.assert_array_equal(p.b, q.b)
    path = next(tmp_path.glob("feasible-*.json"))
    document = json.loads(path.read_text())
    document["sets"]["sets"][0]["members"][0]["b"][0] += 1.0  # tamper: checksum must fail
    path.write_text(json.dumps(document))
    with pytest.warns(RuntimeWarning, match="fails its checksum"):
        third = load_or_compute(drone, tmp_path)
    assert not third.from_cache
    path.write_text(path.read_text()[:100])  # truncated file
    with pytest.warns(RuntimeWarning, match="not a valid cache entry"):
        assert not load_or_compute(drone, tmp_path).from_cache
    assert FeasibleSets.from_json(third.to_json()).n_polytopes == third.n_polytopes


def _sample_in(members, count, rng):
    lower, upper = ops.bounding_box(members[0])
    for m in members[1:]:
        lo, hi = ops.bounding_box(m)
        lower, upper = np.minimum(lower, lo), np.maximum(upper, hi)
    points = []
    while len(points) < count:
        draws = lower + (upper - lower) * rng.random((200, lower.size))
        inside = np.any([m.contains(draws, tol=0.0) for m in members], axis=0)
        points.extend(draws[inside])
    return np.array(points[:count])


def _rollout_check(scenario, sets, t0, indices, starts, model, rng):
    form, system = scenario.normal_form, scenario.system
    T = form.horizon
    for x in starts:
        states = [x]
        current, remaining = x, indices
        for t in range(t0, T):
            u = one_step_input(scenario, sets, t, remaining, current)
            assert u is not None, f"safe {current} at t={t}, I={sorted(remaining)}: no input"
            assert scenario.U.contains(u, tol=1e-7)
            w = sample_disturbances(scenario.W, model, 1, rng)[0]
            nxt = system.step(current, u, w)
            remaining = form.update(remaining, current, t)
            current = nxt
            states.append(current)
        rho = remaining_robustness(form, indices, np.array(states), t0)
        assert rho >= -1e-7, f"violation from safe state {x} at t={t0}: ρ = {rho}"


def _rollouts_from_the_sets(scenario, sets, instants, per_set: int, model, rng) -> int:
    """:func:`_rollout_check` from ``per_set`` sampled points of every nonempty ``𝔛_t^I``,
    ``t`` in ``instants``; returns how many sets were checked."""
    checked = 0
    for t0 in instants:
        for indices in scenario.normal_form.remaining_sets(t0):
            members = sets.get(t0, indices)
            if members:
                checked += 1
                _rollout_check(scenario, sets, t0, indices, _sample_in(members, per_set, rng),
                               model, rng)
    return checked


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_drone_safe_states_never_lead_to_violation(drone, drone_sets, model):
    _rollouts_from_the_sets(drone, drone_sets, (0, 4, 9, 14), 12, model,
                            np.random.default_rng(11))


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_planar_safe_states_never_lead_to_violation(planar, planar_sets, model):
    assert planar_sets.contains(0, planar.normal_form.all_indices, planar.x0)
    _rollouts_from_the_sets(planar, planar_sets, (0, 7, 12), 6, model, np.random.default_rng(12))

