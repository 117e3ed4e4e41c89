"""Syntax tree of the STL fragment (paper eq. (2), DESIGN.md §1).

State formulae (no time)::

    φ ::= true | μ(x) ≥ 0 | ¬φ | φ ∧ φ | φ ∨ φ        with μ(x) = aᵀx − b

Task formulae (one temporal operator each, no nesting)::

    Φ ::= F[a,b] φ | G[a,b] φ | φ U[a,b] φ | φ U'[a,b] φ | Φ ∧ Φ

Nodes are plain frozen data: they know nothing of robustness, sets or solvers. Temporal
operators stay interval nodes; they are unrolled only where the horizon and the current instant
are known. Integer time bounds, ``0 ≤ a ≤ b``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.errors import SpecError


# --------------------------------------------------------------------------- operators
class _Operators:
    """``&`` (∧, or a :class:`Task` of temporal parts), ``|`` (∨) and ``~`` (¬) on formulae;
    the rules are in :mod:`stmpc.spec.builder`."""

    __slots__ = ()

    def __and__(self, other: object):
        from stmpc.spec.builder import conjunction

        return conjunction(self, other)

    def __or__(self, other: object):
        from stmpc.spec.builder import disjunction

        return disjunction(self, other)

    def __invert__(self):
        from stmpc.spec.builder import negation

        return negation(self)


# --------------------------------------------------------------------------- state formulae
@dataclass(frozen=True)
class Predicate(_Operators):
    """Linear predicate ``μ(x) = coeffs·x − bound ≥ 0`` over the scenario's state vector.

    ``coeffs`` has one entry per state (in the order of the scenario's state names). The
    robustness of the predicate at ``x`` is ``μ(x)`` itself (not normalised), as in rtamt.
    ``text`` is the source text, kept for messages and plots.
    """

    coeffs: tuple[float, ...]
    bound: float
    text: str = ""

    def __post_init__(self) -> None:
        if not all(np.isfinite(self.coeffs)) or not np.isfinite(self.bound):
            raise SpecError(f"predicate {self.text or self.coeffs!r} has a non-finite number")

    def value(self, x: np.ndarray) -> np.ndarray:
        """``μ(x)`` for states ``x`` of shape ``(..., n)``; returns shape ``(...)``."""
        return np.asarray(x, dtype=float) @ np.asarray(self.coeffs) - self.bound


@dataclass(frozen=True)
class TrueFormula(_Operators):
    """The formula ``true`` (robustness +∞)."""


@dataclass(frozen=True)
class Not(_Operators):
    """Negation ``¬φ``: robustness ``−ρ_φ``."""

    child: StateFormula


@dataclass(frozen=True)
class And(_Operators):
    """Conjunction ``φ1 ∧ … ∧ φk``: robustness is the minimum."""

    children: tuple[StateFormula, ...]


@dataclass(frozen=True)
class Or(_Operators):
    """Disjunction ``φ1 ∨ … ∨ φk`` (derived, ``¬(¬φ1 ∧ …)``): robustness is the maximum."""

    children: tuple[StateFormula, ...]


StateFormula = Predicate | TrueFormula | Not | And | Or

TRUE = TrueFormula()


# --------------------------------------------------------------------------- task formulae
@dataclass(frozen=True)
class Interval:
    """Integer time window ``[a, b]`` with ``0 ≤ a ≤ b``, relative to the task's start."""

    a: int
    b: int

    def __post_init__(self) -> None:
        if int(self.a) != self.a or int(self.b) != self.b:
            raise SpecError(f"interval [{self.a}, {self.b}] must have integer bounds")
        if self.a < 0:
            raise SpecError(f"interval [{self.a}, {self.b}] starts before 0")
        if self.b < self.a:
            raise SpecError(f"interval [{self.a}, {self.b}] is reversed or empty")


@dataclass(frozen=True)
class Eventually(_Operators):
    """``F[a,b] φ``: φ holds at some instant of ``[a, b]``."""

    interval: Interval
    body: StateFormula


@dataclass(frozen=True)
class Always(_Operators):
    """``G[a,b] φ``: φ holds at every instant of ``[a, b]``."""

    interval: Interval
    body: StateFormula


@dataclass(frozen=True)
class Until(_Operators):
    """``φ1 U[a,b] φ2``: φ2 at some ``t' ∈ [a, b]`` and φ1 at every instant of ``[0, t']``."""

    interval: Interval
    left: StateFormula
    right: StateFormula


@dataclass(frozen=True)
class UntilPrime(_Operators):
    """``φ1 U'[a,b] φ2``: φ2 at some ``t' ∈ [a, b]`` and φ1 at every instant of ``[a, t']``.

    The witness instant ``t'`` is included, so both hold there (DESIGN.md §1).
    """

    interval: Interval
    left: StateFormula
    right: StateFormula


TemporalFormula = Eventually | Always | Until | UntilPrime


@dataclass(frozen=True)
class Task(_Operators):
    """A task: the conjunction ``Φ_1 ∧ … ∧ Φ_N`` of temporal sub-formulae (paper eq. (3)).

    ``text`` is the source text when the task was parsed, ``""`` when built in Python.
    """

    parts: tuple[TemporalFormula, ...]
    text: str = ""

    def __post_init__(self) -> None:
        if not self.parts:
            raise SpecError("a task needs at least one temporal sub-formula")
        for part in self.parts:
            if not isinstance(part, (Eventually, Always, Until, UntilPrime)):
                raise SpecError(
                    f"a task is a conjunction of temporal sub-formulae; got {type(part).__name__}"
                )

    @property
    def end(self) -> int:
        """The last instant any sub-formula looks at (``max_i b_i``)."""
        return max(part.interval.b for part in self.parts)


def predicates_of(formula: StateFormula) -> list[Predicate]:
    """All predicates in a state formula, in order of appearance."""
    if isinstance(formula, Predicate):
        return [formula]
    if isinstance(formula, TrueFormula):
        return []
    if isinstance(formula, Not):
        return predicates_of(formula.child)
    return [p for child in formula.children for p in predicates_of(child)]


