"""Test-only generator of small random Problem 1 instances (systems, sets, tasks)."""

from __future__ import annotations

import numpy as np

from stmpc.geometry.polytope import HPolytope
from stmpc.problem.cost import Cost, QuadraticInputCost
from stmpc.problem.scenario import Scenario
from stmpc.problem.system import LinearSystem
from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    Interval,
    Not,
    Or,
    Predicate,
    Task,
    Until,
    UntilPrime,
)


def _predicate(rng: np.random.Generator, x0: np.ndarray, offset: tuple[float, float]
               ) -> Predicate:
    """``a·x ≥ a·x0 + δ`` with a random unit ``a`` and ``δ`` uniform in ``offset``."""
    a = rng.normal(size=x0.size)
    a /= np.linalg.norm(a)
    bound = float(a @ x0 + rng.uniform(*offset))
    return Predicate(tuple(float(v) for v in a), bound)


def _formula(rng: np.random.Generator, x0: np.ndarray, offset: tuple[float, float],
             boolean: bool):
    """A predicate, or (with ``boolean``) a small ∧/∨/¬ of predicates."""
    if not boolean:
        return _predicate(rng, x0, offset)
    kind = rng.integers(3)
    p, q = _predicate(rng, x0, offset), _predicate(rng, x0, offset)
    if kind == 0:
        return Or((p, q))
    if kind == 1:  # ¬(a·x ≥ c) with c above the state: a·x ≤ c
        lo, hi = offset
        return Not(_predicate(rng, x0, (-hi, -lo)))
    return And((p, Or((q, _predicate(rng, x0, offset)))))


def random_scenario(rng: np.random.Generator, max_parts: int = 4,
                    cost: Cost | None = None) -> Scenario:
    """A random 1–3-state linear system with a 2–``max_parts``-part task over a horizon of
    4–7, with ``cost`` (default ``Σ‖u_k‖²``)."""
    n = int(rng.integers(1, 4))
    m = int(rng.integers(1, min(n, 2) + 1))
    A = np.eye(n) + 0.25 * rng.normal(size=(n, n))
    radius = max(abs(np.linalg.eigvals(A)))
    if radius > 1.15:
        A *= 1.15 / radius
    B = 0.6 * rng.normal(size=(n, m))
    if m == 2 and rng.random() < 0.5:  # a diamond, not a box
        U = HPolytope(np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]),
                      np.full(4, 1.5))
    else:
        U = HPolytope.box(-np.ones(m), np.ones(m))
    X = HPolytope.box(-8 * np.ones(n), 8 * np.ones(n))
    x0 = rng.uniform(-1, 1, size=n)
    T = int(rng.integers(4, 8))
    parts = []
    for _ in range(int(rng.integers(2, max_parts + 1))):
        a = int(rng.integers(0, T))
        b = int(min(T, a + rng.integers(0, 5)))
        boolean = rng.random() < 0.35
        kind = rng.integers(4)
        if kind == 0:
            parts.append(Always(Interval(a, b), _formula(rng, x0, (-2.5, -0.3), boolean)))
        elif kind == 1:
            parts.append(Eventually(Interval(a, b), _formula(rng, x0, (0.0, 2.0), boolean)))
        elif kind == 2:
            keep = _formula(rng, x0, (-3.0, -0.5), False) if rng.random() < 0.7 else TRUE
            parts.append(UntilPrime(Interval(a, b), keep,
                                    _formula(rng, x0, (0.0, 2.0), boolean)))
        else:
            parts.append(Until(Interval(a, b), _formula(rng, x0, (-3.0, -0.5), False),
                               _formula(rng, x0, (0.0, 2.0), False)))
    system = LinearSystem(A, B, tuple(f"x{i}" for i in range(n)), tuple(f"u{i}" for i in range(m)))
    return Scenario(name="random", system=system, X=X, U=U,
                    W=HPolytope.box(-0.01 * np.ones(n), 0.01 * np.ones(n)), x0=x0, horizon=T,
                    task=Task(tuple(parts)), cost=cost or QuadraticInputCost())
