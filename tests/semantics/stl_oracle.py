"""Test-only oracles for the robust semantics: a direct recursive evaluator on the syntax tree,
a Boolean monitor, random formulae of the fragment, and a translation to rtamt's language.

Nothing here uses :mod:`stmpc.spec.regions` or :mod:`stmpc.semantics`: the evaluator walks the
syntax tree with plain Python loops, so it checks the DNF rewriting and the vectorised windows.
"""

from __future__ import annotations

import math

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
    TrueFormula,
    Until,
    UntilPrime,
)

INF = math.inf


# --------------------------------------------------------------------------- direct evaluator
def direct_state(formula: StateFormula, x: np.ndarray) -> float:
    """``ρ_φ(x)`` by recursion on the tree (predicate value summed term by term)."""
    if isinstance(formula, TrueFormula):
        return INF
    if isinstance(formula, Predicate):
        return sum(float(c) * float(v) for c, v in zip(formula.coeffs, x, strict=True)) - float(
            formula.bound
        )
    if isinstance(formula, Not):
        return -direct_state(formula.child, x)
    if isinstance(formula, And):
        return min((direct_state(c, x) for c in formula.children), default=INF)
    if isinstance(formula, Or):
        return max((direct_state(c, x) for c in formula.children), default=-INF)
    raise TypeError(formula)


def direct_until(rho1: list[float], rho2: list[float], a: int, b: int, keep_from: int) -> float:
    """``max_{t' ∈ [a,b]} min(ρ2(t'), min_{t'' ∈ [keep_from, t']} ρ1(t''))`` by double loop."""
    best = -INF
    for tw in range(a, b + 1):
        held = INF
        for tk in range(keep_from, tw + 1):
            held = min(held, rho1[tk])
        best = max(best, min(rho2[tw], held))
    return best


def direct_part(part: TemporalFormula, states: np.ndarray) -> float:
    """Robustness at 0 of one temporal part, straight from the definitions (DESIGN.md §1)."""
    a, b = part.interval.a, part.interval.b
    if isinstance(part, Always):
        return min(direct_state(part.body, states[t]) for t in range(a, b + 1))
    if isinstance(part, Eventually):
        return max(direct_state(part.body, states[t]) for t in range(a, b + 1))
    rho1 = [direct_state(part.left, x) for x in states]
    rho2 = [direct_state(part.right, x) for x in states]
    keep_from = 0 if isinstance(part, Until) else a
    return direct_until(rho1, rho2, a, b, keep_from)


def direct_task(task: Task, states: np.ndarray) -> float:
    """Robustness at 0 of a task: the minimum over its parts."""
    return min(direct_part(part, states) for part in task.parts)


# --------------------------------------------------------------------------- Boolean monitor
def holds_state(formula: StateFormula, x: np.ndarray) -> bool:
    """Boolean satisfaction of a state formula (closed predicates ``μ ≥ 0``)."""
    if isinstance(formula, TrueFormula):
        return True
    if isinstance(formula, Predicate):
        return float(np.dot(formula.coeffs, x)) - formula.bound >= 0.0
    if isinstance(formula, Not):
        return not holds_state(formula.child, x)
    if isinstance(formula, And):
        return all(holds_state(c, x) for c in formula.children)
    if isinstance(formula, Or):
        return any(holds_state(c, x) for c in formula.children)
    raise TypeError(formula)


def holds_task(task: Task, states: np.ndarray) -> bool:
    """Boolean satisfaction at 0 with quantifiers over instants (the U' witness keeps φ1)."""
    for part in task.parts:
        a, b = part.interval.a, part.interval.b
        if isinstance(part, Always):
            ok = all(holds_state(part.body, states[t]) for t in range(a, b + 1))
        elif isinstance(part, Eventually):
            ok = any(holds_state(part.body, states[t]) for t in range(a, b + 1))
        else:
            keep_from = 0 if isinstance(part, Until) else a
            ok = any(
                holds_state(part.right, states[tw])
                and all(holds_state(part.left, states[tk]) for tk in range(keep_from, tw + 1))
                for tw in range(a, b + 1)
            )
        if not ok:
            return False
    return True


# --------------------------------------------------------------------------- random formulae
def random_predicate(rng: np.random.Generator, dim: int, scale: float = 2.0) -> Predicate:
    """``c·x − d ≥ 0`` over a random nonempty subset of the ``dim`` states; 3-decimal numbers."""
    support = rng.random(dim) < 0.6
    support[rng.integers(dim)] = True
    coeffs = np.where(support, np.round(rng.uniform(-scale, scale, dim), 3), 0.0)
    coeffs[support & (coeffs == 0.0)] = 0.5
    bound = float(np.round(rng.uniform(-scale, scale), 3))
    return Predicate(tuple(float(c) for c in coeffs), bound)


def random_state_formula(
    rng: np.random.Generator, dim: int, depth: int = 2, allow_true: bool = True
) -> StateFormula:
    """A random ¬/∧/∨ tree of linear predicates, at most ``depth`` Boolean levels."""
    roll = rng.random()
    if depth == 0 or roll < 0.35:
        if allow_true and roll < 0.03:
            return TRUE
        return random_predicate(rng, dim)
    if roll < 0.5:
        return Not(random_state_formula(rng, dim, depth - 1, allow_true))
    children = tuple(
        random_state_formula(rng, dim, depth - 1, allow_true) for _ in range(rng.integers(2, 4))
    )
    return And(children) if roll < 0.75 else Or(children)


def random_interval(rng: np.random.Generator, horizon: int) -> Interval:
    """Integer window ``[a, b]`` with ``0 ≤ a ≤ b ≤ horizon``."""
    a = int(rng.integers(0, horizon + 1))
    b = int(rng.integers(a, horizon + 1))
    return Interval(a, b)


def random_part(rng: np.random.Generator, dim: int, horizon: int, kind: str | None = None
                ) -> TemporalFormula:
    """One random F, G, U or U' formula (``kind`` one of ``"F" "G" "U" "U'"``, random if None)."""
    kind = kind or str(rng.choice(["F", "G", "U", "U'"]))
    interval = random_interval(rng, horizon)
    if kind == "F":
        return Eventually(interval, random_state_formula(rng, dim))
    if kind == "G":
        return Always(interval, random_state_formula(rng, dim))
    left, right = random_state_formula(rng, dim), random_state_formula(rng, dim)
    return Until(interval, left, right) if kind == "U" else UntilPrime(interval, left, right)


def random_task(rng: np.random.Generator, dim: int, horizon: int, max_parts: int = 3) -> Task:
    """A conjunction of 1..max_parts random temporal parts."""
    count = int(rng.integers(1, max_parts + 1))
    return Task(tuple(random_part(rng, dim, horizon) for _ in range(count)))


def random_signal(rng: np.random.Generator, steps: int, dim: int) -> np.ndarray:
    """A random walk ``(steps+1, dim)`` around 0, so predicates change sign along it."""
    return np.cumsum(rng.normal(0.0, 0.7, (steps + 1, dim)), axis=0) + rng.normal(0, 0.5, dim)


# --------------------------------------------------------------------------- rtamt translation
TOP = "top"  # an input signal that is +∞ at every instant: ``top >= 0`` has robustness +∞


def rtamt_state(formula: StateFormula) -> str:
    """rtamt text of a state formula; a predicate ``c·x − d ≥ 0`` is ``(c0*x0 + …) >= d``,
    whose rtamt robustness is ``lhs − rhs = μ(x)``."""
    if isinstance(formula, TrueFormula):
        return f"({TOP} >= 0)"
    if isinstance(formula, Predicate):
        terms = [f"{c!r}*x{k}" for k, c in enumerate(formula.coeffs) if c != 0.0]
        lhs = " + ".join(terms) if terms else "0.0"
        return f"(({lhs}) >= {float(formula.bound)!r})"
    if isinstance(formula, Not):
        return f"(not {rtamt_state(formula.child)})"
    if isinstance(formula, (And, Or)):
        if not formula.children:
            return rtamt_state(TRUE if isinstance(formula, And) else Not(TRUE))
        op = " and " if isinstance(formula, And) else " or "
        return "(" + op.join(rtamt_state(c) for c in formula.children) + ")"
    raise TypeError(formula)


def rtamt_part(part: TemporalFormula) -> str:
    """rtamt text of one temporal part, evaluated at instant 0.

    rtamt's discrete-time ``ψ1 until[a,b] ψ2`` at ``t`` is (read off
    ``StlDiscreteTimeOfflineAstVisitor.visitTimedUntil``)
    ``max_{t' ∈ [t+a, t+b]} min(ρ_ψ2(t'), min_{t'' ∈ [t, t'−1]} ρ_ψ1(t''))``: ψ1 is required
    strictly before the witness only. Hence, with ``ψ2 = φ1 ∧ φ2``,

    * ``φ1 U[a,b] φ2  ≡  φ1 until[a,b] (φ1 ∧ φ2)``  (the witness then also keeps φ1), and
    * ``φ1 U'[a,b] φ2 ≡  eventually[a,a] (φ1 until[0,b−a] (φ1 ∧ φ2))``: ``eventually[a,a] ψ``
      at 0 is ``ρ_ψ(a)``, which moves the start of the keep window from 0 to ``a``.
    """
    a, b = part.interval.a, part.interval.b
    if isinstance(part, Always):
        return f"(always[{a},{b}] {rtamt_state(part.body)})"
    if isinstance(part, Eventually):
        return f"(eventually[{a},{b}] {rtamt_state(part.body)})"
    left, right = rtamt_state(part.left), rtamt_state(part.right)
    witness = f"({left} and {right})"
    if isinstance(part, Until):
        return f"({left} until[{a},{b}] {witness})"
    return f"(eventually[{a},{a}] ({left} until[0,{b - a}] {witness}))"


def rtamt_task(task: Task) -> str:
    """rtamt text of a task: the conjunction of its parts."""
    return " and ".join(rtamt_part(part) for part in task.parts)


def rtamt_robustness(text: str, states: np.ndarray) -> float:
    """Robustness at instant 0 of the rtamt formula ``text`` on ``states`` ``(K+1, n)``, by
    rtamt's offline discrete-time monitor (sampling period 1).

    rtamt 0.4 fails on a one-sample signal (``duration`` unbound in ``evaluate``), so one copy
    of the last state is appended; the value at 0 of a formula that looks no further than ``K``
    does not depend on it.
    """
    import rtamt

    states = np.vstack([states, states[-1:]])

    spec = rtamt.StlDiscreteTimeSpecification()
    n = states.shape[1]
    for k in range(n):
        spec.declare_var(f"x{k}", "float")
    spec.declare_var(TOP, "float")
    spec.spec = text
    spec.parse()
    data = {"time": list(range(states.shape[0])), TOP: [INF] * states.shape[0]}
    for k in range(n):
        data[f"x{k}"] = [float(v) for v in states[:, k]]
    return float(spec.evaluate(data)[0][1])
