"""Randomised checks of the robust semantics against the direct evaluator on the syntax tree,
the normal form, and the Boolean semantics (all seeded)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from stl_oracle import (
    direct_state,
    direct_task,
    direct_until,
    holds_task,
    random_signal,
    random_state_formula,
    random_task,
)

from stmpc.semantics import (
    remaining_robustness,
    remaining_robustness_offset,
    state_trace,
    task_robustness,
    task_robustness_batch,
)
from stmpc.spec.normal_form import NormalForm, normalize


def same(x: float, y: float, tol: float = 1e-9) -> bool:
    """Equal up to ``tol``, with equal infinities counted as equal."""
    return x == y or abs(x - y) <= tol


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_region_robustness_matches_direct_recursion(dim):
    rng = np.random.default_rng(100 + dim)
    for _ in range(150):
        formula = random_state_formula(rng, dim, depth=4)
        xs = rng.normal(0, 2, (7, dim))
        got = state_trace(formula, xs)
        want = [direct_state(formula, x) for x in xs]
        assert all(same(g, w) for g, w in zip(got, want, strict=True)), formula


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_task_robustness_matches_direct_evaluator(dim):
    rng = np.random.default_rng(200 + dim)
    for _ in range(150):
        task = random_task(rng, dim, horizon=10)
        states = random_signal(rng, task.end + int(rng.integers(0, 3)), dim)
        assert same(task_robustness(task, states), direct_task(task, states)), task


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_normal_form_preserves_robustness(dim):
    # U = U' ∧ G[0,a] φ1 and F = true U' are exact for robustness, so the all-indices
    # remaining formula at 0 has the task's robustness.
    rng = np.random.default_rng(300 + dim)
    for _ in range(150):
        task = random_task(rng, dim, horizon=10, max_parts=4)
        horizon = task.end + int(rng.integers(0, 3))
        form = normalize(task, dim, horizon)
        states = random_signal(rng, horizon, dim)
        rho = remaining_robustness(form, form.all_indices, states, 0)
        assert same(rho, task_robustness(task, states)), task


def direct_remaining(form: NormalForm, indices, states: np.ndarray, t0: int,
                     thresholds: np.ndarray | None = None):
    """Φ̂_{t0}^I on the full trajectory ``states`` (absolute instants), by loops; with
    ``thresholds`` the Boolean value of "every value at t is at least thresholds[t]"."""
    values, verdicts = [math.inf], [True]
    for i in sorted(indices):
        sub = form.subtasks[i]
        if sub.b < t0:
            continue
        s = max(sub.a, t0)
        rho1 = [direct_state(sub.keep, x) for x in states]
        if sub.kind == "G":
            values.append(min(rho1[s : sub.b + 1]))
            if thresholds is not None:
                verdicts.append(all(rho1[t] >= thresholds[t] for t in range(s, sub.b + 1)))
            continue
        rho2 = [direct_state(sub.reach, x) for x in states]
        values.append(direct_until(rho1, rho2, s, sub.b, s))
        if thresholds is not None:
            verdicts.append(
                any(
                    rho2[tw] >= thresholds[tw]
                    and all(rho1[tk] >= thresholds[tk] for tk in range(s, tw + 1))
                    for tw in range(s, sub.b + 1)
                )
            )
    return min(values), all(verdicts)


def test_remaining_robustness_matches_direct_shifted_windows():
    rng = np.random.default_rng(400)
    for _ in range(200):
        dim = int(rng.integers(1, 4))
        task = random_task(rng, dim, horizon=10, max_parts=4)
        horizon = task.end + int(rng.integers(0, 3))
        form = normalize(task, dim, horizon)
        states = random_signal(rng, horizon, dim)
        t0 = int(rng.integers(0, horizon + 1))
        indices = frozenset(i for i in form.all_indices if rng.random() < 0.7)
        got = remaining_robustness(form, indices, states[t0:], t0)
        want, _ = direct_remaining(form, indices, states, t0)
        assert same(got, want), (task, t0, indices)


def test_offset_robustness_is_margin_zero_now_and_k_later():
    # DESIGN.md §3.6: remaining_robustness_offset(..., K) ≥ K  ⟺  every value at t0 is ≥ 0
    # and every later value is ≥ K, checked with Boolean quantifiers.
    rng = np.random.default_rng(500)
    outcomes = set()
    for _ in range(300):
        dim = int(rng.integers(1, 4))
        task = random_task(rng, dim, horizon=8, max_parts=3)
        form = normalize(task, dim, task.end)
        states = random_signal(rng, task.end, dim)
        t0 = int(rng.integers(0, task.end + 1))
        margin = float(rng.uniform(0.0, 1.0))
        indices = frozenset(i for i in form.all_indices if rng.random() < 0.8)
        thresholds = np.full(len(states), margin)
        thresholds[t0] = 0.0
        _, verdict = direct_remaining(form, indices, states, t0, thresholds)
        got = remaining_robustness_offset(form, indices, states[t0:], t0, margin) >= margin
        assert got == verdict, (task, t0, indices, margin)
        outcomes.add(verdict)
    assert outcomes == {True, False}


def test_robustness_sign_is_sound_for_boolean_satisfaction():
    # ρ > 0 ⇒ the trajectory satisfies the task; ρ < 0 ⇒ it violates it.
    rng = np.random.default_rng(600)
    signs = set()
    for _ in range(300):
        dim = int(rng.integers(1, 4))
        task = random_task(rng, dim, horizon=10)
        states = random_signal(rng, task.end, dim)
        rho = task_robustness(task, states)
        if rho > 0:
            assert holds_task(task, states), task
        elif rho < 0:
            assert not holds_task(task, states), task
        signs.add(np.sign(rho))
    assert {-1.0, 1.0} <= signs


def test_batch_matches_loop_on_random_tasks():
    rng = np.random.default_rng(700)
    for _ in range(30):
        dim = int(rng.integers(1, 4))
        task = random_task(rng, dim, horizon=10)
        states = np.stack([random_signal(rng, task.end, dim) for _ in range(5)])
        batch = task_robustness_batch(task, states)
        assert all(same(b, task_robustness(task, s)) for b, s in zip(batch, states, strict=True))
