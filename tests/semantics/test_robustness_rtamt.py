"""Cross-check of the robust semantics against rtamt's offline discrete-time monitor.

The translation of each operator to rtamt's language, and the identities it rests on, are in
:func:`stl_oracle.rtamt_part`.
"""

from __future__ import annotations

import numpy as np
import pytest
from stl_oracle import (
    random_part,
    random_signal,
    random_task,
    rtamt_part,
    rtamt_robustness,
    rtamt_state,
    rtamt_task,
)

from stmpc.semantics import part_robustness, task_robustness
from stmpc.spec.ast import Always, And, Eventually, Interval, Predicate, Task, UntilPrime

pytest.importorskip("rtamt", reason="rtamt (test extra) is not installed")


def same(x: float, y: float, tol: float = 1e-9) -> bool:
    """Equal up to ``tol``, with equal infinities counted as equal."""
    return x == y or abs(x - y) <= tol


def test_rtamt_until_needs_left_only_before_the_witness():
    # The fact the translation rests on: rtamt's until does not ask φ1 at the witness.
    p0 = Predicate((1.0, 0.0), 0.0)
    p1 = Predicate((0.0, 1.0), 0.0)
    states = np.array([[1.0, -1.0], [1.0, -1.0], [-1.0, 2.0]])
    raw = f"({rtamt_state(p0)} until[0,2] {rtamt_state(p1)})"
    assert rtamt_robustness(raw, states) == 1.0
    part = UntilPrime(Interval(0, 2), p0, p1)
    assert rtamt_robustness(rtamt_part(part), states) == -1.0
    assert part_robustness(part, states) == -1.0


def test_drone_task_agrees_with_rtamt():
    def z_in(lo, hi):
        return And((Predicate((1.0, 0.0), lo), Predicate((-1.0, 0.0), -hi)))

    task = Task(
        (
            Eventually(Interval(0, 8), z_in(12, 14)),
            Always(Interval(0, 8), z_in(5, 15)),
            UntilPrime(Interval(12, 20), z_in(13, 23), z_in(11, 15)),
        )
    )
    rng = np.random.default_rng(31)
    base = np.array([6, 7, 8, 9, 10, 11, 12, 13, 13, 13, 13, 13, 13.5, 15, 16, 17, 16, 15, 14,
                     13, 12], dtype=float)
    for _ in range(10):
        states = np.column_stack([base + rng.normal(0, 0.8, 21), rng.uniform(-5, 5, 21)])
        assert same(task_robustness(task, states), rtamt_robustness(rtamt_task(task), states))


@pytest.mark.parametrize("kind", ["F", "G", "U", "U'"])
def test_each_operator_agrees_with_rtamt(kind):
    rng = np.random.default_rng({"F": 1, "G": 2, "U": 3, "U'": 4}[kind])
    for _ in range(60):
        dim = int(rng.integers(1, 4))
        part = random_part(rng, dim, horizon=8, kind=kind)
        states = random_signal(rng, part.interval.b + int(rng.integers(0, 3)), dim)
        ours = part_robustness(part, states)
        theirs = rtamt_robustness(rtamt_part(part), states)
        assert same(ours, theirs), (part, ours, theirs)


def test_random_tasks_agree_with_rtamt():
    rng = np.random.default_rng(2024)
    for _ in range(500):
        dim = int(rng.integers(1, 4))
        task = random_task(rng, dim, horizon=10, max_parts=3)
        states = random_signal(rng, task.end + int(rng.integers(0, 3)), dim)
        ours = task_robustness(task, states)
        theirs = rtamt_robustness(rtamt_task(task), states)
        assert same(ours, theirs), (task, ours, theirs)
