"""Random formulae and tasks for the spec-layer tests (seeded through a numpy Generator)."""

from __future__ import annotations

import numpy as np

from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    Interval,
    Not,
    Or,
    Predicate,
    StateFormula,
    Task,
    TemporalFormula,
    Until,
    UntilPrime,
)

SPECIAL = (0.0, -0.0, 1.0, -1.0, 2.0, 0.5, 5e-324, 1e-300, 1e300, 1e15, 123456789.125, -7.0)


def state_names(n: int) -> tuple[str, ...]:
    """``("z", "vz")`` for n = 2, else ``x0, x1, …``."""
    return ("z", "vz") if n == 2 else tuple(f"x{k}" for k in range(n))


def random_number(rng: np.random.Generator) -> float:
    """A float of a random kind: special values, small integers, or any magnitude."""
    kind = rng.integers(4)
    if kind == 0:
        return float(rng.choice(SPECIAL))
    if kind == 1:
        return float(rng.integers(-20, 21))
    if kind == 2:
        return float(np.round(rng.normal() * 10, 2))
    return float(rng.normal() * 10.0 ** rng.integers(-12, 12))


def random_predicate(rng: np.random.Generator, n: int) -> Predicate:
    """``c·x − b ≥ 0`` with random, sometimes zero, coefficients."""
    coeffs = tuple(random_number(rng) if rng.random() < 0.7 else 0.0 for _ in range(n))
    return Predicate(coeffs, random_number(rng))


def random_state_formula(rng: np.random.Generator, n: int, depth: int = 3) -> StateFormula:
    """A random state formula with binary ``And``/``Or`` (as parser and builder make them)."""
    roll = rng.random() if depth > 0 else rng.random() * 0.45
    if roll < 0.3:
        return random_predicate(rng, n)
    if roll < 0.37:
        return TRUE
    if roll < 0.45:  # a range, sometimes empty (then it is printed as a plain conjunction)
        p = random_predicate(rng, n)
        lo = p.bound
        hi = lo + abs(random_number(rng)) if rng.random() < 0.8 else lo - 1.0
        return And((p, Predicate(tuple(-c for c in p.coeffs), -hi)))
    if roll < 0.6:
        return Not(random_state_formula(rng, n, depth - 1))
    pair = (random_state_formula(rng, n, depth - 1), random_state_formula(rng, n, depth - 1))
    return And(pair) if roll < 0.8 else Or(pair)


def random_temporal(rng: np.random.Generator, n: int, horizon: int = 30) -> TemporalFormula:
    """One of F, G, U, U' over a random window inside ``[0, horizon]``."""
    a = int(rng.integers(0, horizon + 1))
    b = int(rng.integers(a, horizon + 1))
    kind = rng.integers(4)
    if kind == 0:
        return Eventually(Interval(a, b), random_state_formula(rng, n))
    if kind == 1:
        return Always(Interval(a, b), random_state_formula(rng, n))
    cls = Until if kind == 2 else UntilPrime
    return cls(Interval(a, b), random_state_formula(rng, n, 2), random_state_formula(rng, n, 2))


def random_task(rng: np.random.Generator, n: int, horizon: int = 30) -> Task:
    """A task of one to four random temporal parts."""
    size = int(rng.integers(1, 5))
    return Task(tuple(random_temporal(rng, n, horizon) for _ in range(size)))
