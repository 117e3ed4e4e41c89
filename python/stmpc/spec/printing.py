"""Tasks and state formulae back to text that :mod:`stmpc.spec.parser` reads (DESIGN.md §1).

Everything is printed from the numbers (``coeffs``, ``bound``), never from ``Predicate.text``,
with floats in their shortest exact form (``repr``), so that for every task ``t`` built from
binary ``And``/``Or`` nodes (as the parser and the builder make them)::

    without_text(parse_task(format_task(t, names), names)) == without_text(t)

A predicate ``μ = c·x − b ≥ 0`` prints as ``c·x >= b``, or as ``(−c)·x <= −b`` when every
non-zero coefficient is negative (``z <= 14`` rather than ``-z >= -14``); the pair
``And((e >= lo, e <= hi))`` prints as ``e in [lo, hi]``. ``And``/``Or`` with other than two
children print as a left-nested chain (same robustness, not the same object).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TypeVar

from stmpc.spec.ast import (
    Always,
    And,
    Eventually,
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

_T = TypeVar("_T")


def format_number(value: float) -> str:
    """Shortest text that reads back to exactly ``value`` (``12`` for 12.0, else ``repr``)."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def format_linear(coeffs: Sequence[float], state_names: Sequence[str]) -> str:
    """``c·x`` as ``"z - 0.5*vz"`` (zero terms left out; ``"0"`` when all are zero)."""
    if len(coeffs) != len(state_names):
        raise ValueError(f"{len(coeffs)} coefficients for {len(state_names)} state names")
    out = ""
    for c, name in zip(coeffs, state_names, strict=True):
        if c == 0:
            continue
        magnitude = name if abs(c) == 1 else f"{format_number(abs(c))}*{name}"
        if not out:
            out = f"-{magnitude}" if c < 0 else magnitude
        else:
            out += f" - {magnitude}" if c < 0 else f" + {magnitude}"
    return out or "0"


def format_predicate_parts(
    coeffs: Sequence[float], bound: float, state_names: Sequence[str]
) -> str:
    """The predicate ``coeffs·x − bound ≥ 0`` as text (see the module docstring)."""
    nonzero = [c for c in coeffs if c != 0]
    if nonzero and all(c < 0 for c in nonzero):
        return f"{format_linear([-c for c in coeffs], state_names)} <= {format_number(-bound)}"
    return f"{format_linear(coeffs, state_names)} >= {format_number(bound)}"


def format_predicate(predicate: Predicate, state_names: Sequence[str]) -> str:
    """A :class:`Predicate` as text, from its numbers."""
    return format_predicate_parts(predicate.coeffs, predicate.bound, state_names)


def format_range(
    coeffs: Sequence[float], lo: float, hi: float, state_names: Sequence[str]
) -> str:
    """``lo ≤ coeffs·x ≤ hi`` as ``"e in [lo, hi]"``."""
    return f"{format_linear(coeffs, state_names)} in [{format_number(lo)}, {format_number(hi)}]"


def _as_range(formula: StateFormula) -> tuple[tuple[float, ...], float, float] | None:
    """``(c, lo, hi)`` when ``formula`` is ``And((c·x >= lo, c·x <= hi))`` with ``lo ≤ hi``."""
    if not isinstance(formula, And) or len(formula.children) != 2:
        return None
    low, high = formula.children
    if not isinstance(low, Predicate) or not isinstance(high, Predicate):
        return None
    if len(low.coeffs) != len(high.coeffs):
        return None
    if any(h != -c for c, h in zip(low.coeffs, high.coeffs, strict=True)):
        return None
    lo, hi = low.bound, -high.bound
    return (low.coeffs, lo, hi) if lo <= hi else None


def _is_atomic(formula: StateFormula) -> bool:
    return not isinstance(formula, (And, Or)) or _as_range(formula) is not None


def format_state_formula(formula: StateFormula, state_names: Sequence[str]) -> str:
    """A state formula as text: ``true``, predicates, ``!``, ``&``, ``|`` and parentheses."""
    names = tuple(state_names)
    if isinstance(formula, TrueFormula):
        return "true"
    if isinstance(formula, Predicate):
        return format_predicate(formula, names)
    if isinstance(formula, Not):
        inner = format_state_formula(formula.child, names)
        bare = isinstance(formula.child, (TrueFormula, Not))
        return f"!{inner}" if bare else f"!({inner})"
    if isinstance(formula, (And, Or)):
        as_range = _as_range(formula)
        if as_range is not None:
            return format_range(*as_range, names)
        children = formula.children
        if not children:
            return "true" if isinstance(formula, And) else "!true"
        parts = []
        for k, child in enumerate(children):
            text = format_state_formula(child, names)
            left_chain = k == 0 and type(child) is type(formula)
            parts.append(text if _is_atomic(child) or left_chain else f"({text})")
        return (" & " if isinstance(formula, And) else " | ").join(parts)
    raise TypeError(f"not a state formula: {formula!r}")


def _body(formula: StateFormula, names: tuple[str, ...]) -> str:
    if isinstance(formula, TrueFormula):
        return "true"
    return f"({format_state_formula(formula, names)})"


def format_temporal(formula: TemporalFormula, state_names: Sequence[str]) -> str:
    """One temporal sub-formula as text, e.g. ``"F[0, 8] (z in [12, 14])"``."""
    if not isinstance(formula, (Eventually, Always, Until, UntilPrime)):
        raise TypeError(f"not a temporal formula: {formula!r}")
    names = tuple(state_names)
    window = f"[{formula.interval.a}, {formula.interval.b}]"
    if isinstance(formula, Eventually):
        return f"F{window} {_body(formula.body, names)}"
    if isinstance(formula, Always):
        return f"G{window} {_body(formula.body, names)}"
    op = "U'" if isinstance(formula, UntilPrime) else "U"
    return f"{_body(formula.left, names)} {op}{window} {_body(formula.right, names)}"


def format_task(task: Task, state_names: Sequence[str]) -> str:
    """A task as text: its temporal parts joined by ``&``."""
    return " & ".join(format_temporal(part, state_names) for part in task.parts)


def without_text(obj: _T) -> _T:
    """A copy of a task or formula with every ``text`` set to ``""`` (compare spellings away)."""
    if isinstance(obj, Predicate):
        return dataclasses.replace(obj, text="")
    if isinstance(obj, TrueFormula):
        return obj
    if isinstance(obj, Not):
        return Not(without_text(obj.child))
    if isinstance(obj, (And, Or)):
        return type(obj)(tuple(without_text(c) for c in obj.children))
    if isinstance(obj, (Eventually, Always)):
        return type(obj)(obj.interval, without_text(obj.body))
    if isinstance(obj, (Until, UntilPrime)):
        return type(obj)(obj.interval, without_text(obj.left), without_text(obj.right))
    if isinstance(obj, Task):
        return Task(tuple(without_text(p) for p in obj.parts), "")
    raise TypeError(f"not a task or formula: {obj!r}")


__all__ = [
    "format_linear", "format_number", "format_predicate", "format_predicate_parts",
    "format_range", "format_state_formula", "format_task", "format_temporal", "without_text",
]
