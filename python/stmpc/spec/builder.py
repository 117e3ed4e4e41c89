"""Building tasks in Python, without text (DESIGN.md §1).

::

    s = StateSpace(("z", "vz"))
    z, vz = s.variables                      # or s["z"], s.z
    drone = task(
        F(0, 8, z.within(12, 14)),
        G(0, 8, z.within(5, 15)),
        U_prime(12, 20, z.within(13, 23), z.within(11, 15)),
    )

Linear expressions take ``+``, ``-`` and multiplication or division by a number; ``<=`` and
``>=`` give a :class:`~stmpc.spec.ast.Predicate` with ``μ(x) = coeffs·x − bound`` (for
``lhs <= rhs``, ``μ = rhs − lhs``; coefficients are not normalised). State formulae combine
with ``&`` (∧), ``|`` (∨) and ``~`` (¬); temporal formulae combine with ``&`` into a
:class:`~stmpc.spec.ast.Task`.

The objects are the parser's: ``&`` and ``|`` are binary and left-associative in both
(``a & b & c`` is ``And((And((a, b)), c))``), ``e.within(lo, hi)`` is the parser's
``e in [lo, hi]``. A predicate's ``text`` is its canonical printed form
(:func:`stmpc.spec.printing.format_predicate`, e.g. ``"z >= 12"``; both halves of a
``within`` carry ``"z in [12, 14]"``), while the parser keeps the source slice; to compare a
built object with a parsed one regardless of spelling use
:func:`stmpc.spec.printing.without_text`.

Pitfall: Python evaluates a chained comparison ``0 <= z <= 5`` as ``(0 <= z) and (z <= 5)``,
which keeps only the second predicate; write ``z.within(0, 5)``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real

from stmpc.errors import SpecError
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
from stmpc.spec.printing import format_predicate_parts, format_range

STATE_TYPES = (Predicate, TrueFormula, Not, And, Or)
TEMPORAL_TYPES = (Eventually, Always, Until, UntilPrime)

#: Words of the task language (case-sensitive); a state may not be named after one of them.
RESERVED_WORDS = frozenset(
    {"F", "G", "U", "true", "false", "not", "and", "or", "in", "eventually", "always", "until"}
)
#: Spellings of non-finite numbers (case-insensitive); rejected as numbers and as state names.
NON_FINITE_WORDS = frozenset({"inf", "infinity", "nan"})
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def check_state_names(state_names: Sequence[str]) -> tuple[str, ...]:
    """The state names as a tuple, after checking they are distinct, non-reserved identifiers."""
    if isinstance(state_names, str):
        raise SpecError(f"state names must be a sequence of names, got the string {state_names!r}")
    names = tuple(state_names)
    for name in names:
        if not isinstance(name, str) or not _NAME.match(name):
            raise SpecError(f"state name {name!r} is not an identifier ([A-Za-z_][A-Za-z0-9_]*)")
        if name in RESERVED_WORDS or name.lower() in NON_FINITE_WORDS:
            raise SpecError(f"state name {name!r} is a reserved word of the task language")
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise SpecError(f"state names {duplicates} appear more than once")
    return names


# --------------------------------------------------------------------------- linear expressions
@dataclass(frozen=True, eq=False)
class LinearExpr:
    """An affine expression ``coeffs·x + const`` over the states of a :class:`StateSpace`.

    ``coeffs`` has one entry per state name. Arithmetic is plain float arithmetic, in the order
    written, identical to the parser's constant folding.
    """

    coeffs: tuple[float, ...]
    const: float
    names: tuple[str, ...]

    __array_ufunc__ = None  # make NumPy scalars defer to the reflected operators below
    __hash__ = None  # type: ignore[assignment]

    @property
    def is_constant(self) -> bool:
        """Whether no state appears (every coefficient is zero)."""
        return not any(self.coeffs)

    def _lift(self, other: object) -> LinearExpr | None:
        if isinstance(other, LinearExpr):
            if other.names != self.names:
                raise SpecError(f"expressions over different states {self.names} and {other.names}")
            return other
        if isinstance(other, Real) and not isinstance(other, bool):
            return LinearExpr((0.0,) * len(self.names), float(other), self.names)
        return None

    def __add__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        if o is None:
            return NotImplemented
        coeffs = tuple(a + b for a, b in zip(self.coeffs, o.coeffs, strict=True))
        return LinearExpr(coeffs, self.const + o.const, self.names)

    def __radd__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        return NotImplemented if o is None else o + self

    def __sub__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        if o is None:
            return NotImplemented
        coeffs = tuple(a - b for a, b in zip(self.coeffs, o.coeffs, strict=True))
        return LinearExpr(coeffs, self.const - o.const, self.names)

    def __rsub__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        return NotImplemented if o is None else o - self

    def __neg__(self) -> LinearExpr:
        return LinearExpr(tuple(-a for a in self.coeffs), -self.const, self.names)

    def __pos__(self) -> LinearExpr:
        return self

    def __mul__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        if o is None:
            return NotImplemented
        if not o.is_constant and not self.is_constant:
            raise SpecError("non-linear term: a product of two expressions with states")
        if o.is_constant:
            return self.scaled(o.const)
        return o.scaled(self.const)

    __rmul__ = __mul__

    def __truediv__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        if o is None:
            return NotImplemented
        if not o.is_constant:
            raise SpecError("non-linear term: division by an expression with states")
        if o.const == 0.0:
            raise SpecError("division by zero")
        return LinearExpr(tuple(a / o.const for a in self.coeffs), self.const / o.const,
                          self.names)

    def __rtruediv__(self, other: object) -> LinearExpr:
        o = self._lift(other)
        return NotImplemented if o is None else o / self

    def __pow__(self, other: object) -> LinearExpr:
        raise SpecError("non-linear term: powers are not linear")

    def scaled(self, factor: float) -> LinearExpr:
        """``factor · (coeffs·x + const)``."""
        return LinearExpr(tuple(a * factor for a in self.coeffs), self.const * factor, self.names)

    def __ge__(self, other: object) -> Predicate:
        o = self._lift(other)
        if o is None:
            return NotImplemented
        return predicate(self, ">=", o)

    def __le__(self, other: object) -> Predicate:
        o = self._lift(other)
        if o is None:
            return NotImplemented
        return predicate(self, "<=", o)

    def __gt__(self, other: object) -> Predicate:
        raise SpecError("strict comparison '>' is not supported: predicates are closed; use >=")

    def __lt__(self, other: object) -> Predicate:
        raise SpecError("strict comparison '<' is not supported: predicates are closed; use <=")

    def __eq__(self, other: object) -> bool:  # type: ignore[override]
        raise SpecError("'==' is not a predicate of the fragment; use e.within(c, c)")

    def __ne__(self, other: object) -> bool:  # type: ignore[override]
        raise SpecError("'!=' is not a predicate of the fragment")

    def within(self, lo: float, hi: float) -> And:
        """``lo ≤ e ≤ hi`` as ``And((e >= lo, e <= hi))``, the parser's ``e in [lo, hi]``."""
        lo_e, hi_e = self._lift(lo), self._lift(hi)
        if lo_e is None or hi_e is None or not (lo_e.is_constant and hi_e.is_constant):
            raise SpecError("the bounds of within(lo, hi) must be numbers")
        if lo_e.const > hi_e.const:
            raise SpecError(f"empty range [{lo}, {hi}]: the lower bound exceeds the upper bound")
        text = format_range(self.coeffs, lo_e.const, hi_e.const, self.names)
        return And((predicate(self, ">=", lo_e, text), predicate(self, "<=", hi_e, text)))


def predicate(lhs: LinearExpr, op: str, rhs: LinearExpr, text: str | None = None) -> Predicate:
    """The predicate ``lhs op rhs`` (``op`` is ``">="`` or ``"<="``) as ``μ = coeffs·x − bound``.

    ``lhs >= rhs`` gives ``μ = lhs − rhs``; ``lhs <= rhs`` gives ``μ = rhs − lhs``. ``text``
    defaults to the canonical printed form.
    """
    diff = lhs - rhs if op == ">=" else rhs - lhs
    coeffs = tuple(c + 0.0 for c in diff.coeffs)  # + 0.0 turns -0.0 into 0.0
    bound = -diff.const + 0.0
    if not all(math.isfinite(c) for c in coeffs) or not math.isfinite(bound):
        raise SpecError("predicate has a non-finite coefficient or bound (overflow?)")
    if text is None:
        text = format_predicate_parts(coeffs, bound, lhs.names)
    return Predicate(coeffs, bound, text)


class StateSpace:
    """The named state components ``x = (x_1, …, x_n)``; ``s["z"]`` or ``s.z`` is the expression
    ``x_k`` (a :class:`LinearExpr`), ``s.variables`` all of them in order."""

    def __init__(self, state_names: Sequence[str]):
        self.names = check_state_names(state_names)

    def __getitem__(self, name: str) -> LinearExpr:
        if name not in self.names:
            raise SpecError(f"unknown state name {name!r} (known: {', '.join(self.names)})")
        k = self.names.index(name)
        coeffs = tuple(1.0 if j == k else 0.0 for j in range(len(self.names)))
        return LinearExpr(coeffs, 0.0, self.names)

    def __getattr__(self, name: str) -> LinearExpr:
        if name.startswith("_") or name == "names":
            raise AttributeError(name)
        try:
            return self[name]
        except SpecError as err:
            raise AttributeError(str(err)) from None

    @property
    def variables(self) -> tuple[LinearExpr, ...]:
        """One expression per state component, in order."""
        return tuple(self[name] for name in self.names)

    def constant(self, value: float) -> LinearExpr:
        """The constant expression ``value``."""
        return LinearExpr((0.0,) * len(self.names), float(value), self.names)

    def __repr__(self) -> str:
        return f"StateSpace({self.names!r})"


# --------------------------------------------------------------------------- formulae
def _state(phi: object, where: str) -> StateFormula:
    if isinstance(phi, STATE_TYPES):
        return phi
    if isinstance(phi, (*TEMPORAL_TYPES, Task)):
        raise SpecError(f"outside the fragment: temporal operators cannot be nested ({where})")
    raise SpecError(f"{where}: expected a state formula, got {type(phi).__name__}")


def conjunction(left: object, right: object) -> StateFormula | Task:
    """``left & right``: ``And((left, right))`` for state formulae, a :class:`Task` (parts
    concatenated) for temporal formulae and tasks; mixing the two is outside the fragment."""
    if isinstance(left, STATE_TYPES) and isinstance(right, STATE_TYPES):
        return And((left, right))
    kinds = (*TEMPORAL_TYPES, Task)
    if isinstance(left, kinds) and isinstance(right, kinds):
        return task(left, right)
    if isinstance(left, (*STATE_TYPES, *kinds)) and isinstance(right, (*STATE_TYPES, *kinds)):
        raise SpecError(
            "outside the fragment: a state formula in a task needs a temporal operator "
            "(a task is a conjunction of F, G, U, U' formulae)"
        )
    return NotImplemented


def disjunction(left: object, right: object) -> StateFormula:
    """``left | right``: ``Or((left, right))`` of two state formulae."""
    if isinstance(left, STATE_TYPES) and isinstance(right, STATE_TYPES):
        return Or((left, right))
    kinds = (*STATE_TYPES, *TEMPORAL_TYPES, Task)
    if isinstance(left, kinds) and isinstance(right, kinds):
        raise SpecError("outside the fragment: a disjunction of temporal formulae")
    return NotImplemented


def negation(phi: object) -> StateFormula:
    """``~phi``: ``Not(phi)`` of a state formula."""
    if isinstance(phi, STATE_TYPES):
        return Not(phi)
    raise SpecError("outside the fragment: a temporal formula cannot be negated")


def F(a: int, b: int, phi: StateFormula) -> Eventually:
    """``F[a,b] phi``: phi at some instant of ``[a, b]``."""
    return Eventually(Interval(a, b), _state(phi, "F"))


def G(a: int, b: int, phi: StateFormula) -> Always:
    """``G[a,b] phi``: phi at every instant of ``[a, b]``."""
    return Always(Interval(a, b), _state(phi, "G"))


def U(a: int, b: int, phi1: StateFormula, phi2: StateFormula) -> Until:
    """``phi1 U[a,b] phi2``: phi2 at some ``t' ∈ [a, b]``, phi1 on ``[0, t']``."""
    return Until(Interval(a, b), _state(phi1, "U"), _state(phi2, "U"))


def U_prime(a: int, b: int, phi1: StateFormula, phi2: StateFormula) -> UntilPrime:
    """``phi1 U'[a,b] phi2``: phi2 at some ``t' ∈ [a, b]``, phi1 on ``[a, t']`` (DESIGN.md §1)."""
    return UntilPrime(Interval(a, b), _state(phi1, "U'"), _state(phi2, "U'"))


eventually, always, until, until_prime = F, G, U, U_prime


def task(*parts: TemporalFormula | Task) -> Task:
    """The :class:`Task` ``Φ_1 ∧ … ∧ Φ_N`` of temporal formulae (tasks are spliced in)."""
    flat: list[TemporalFormula] = []
    for part in parts:
        if isinstance(part, Task):
            flat.extend(part.parts)
        elif isinstance(part, TEMPORAL_TYPES):
            flat.append(part)
        elif isinstance(part, STATE_TYPES):
            raise SpecError(
                "outside the fragment: a state formula in a task needs a temporal operator"
            )
        else:
            raise SpecError(f"a task part must be a temporal formula, got {type(part).__name__}")
    return Task(tuple(flat))


__all__ = [
    "F", "G", "RESERVED_WORDS", "TRUE", "U", "LinearExpr", "StateSpace", "U_prime", "always",
    "check_state_names", "conjunction", "disjunction", "eventually", "negation", "predicate",
    "task", "until", "until_prime",
]
