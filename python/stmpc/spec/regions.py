"""State formulae as unions of polyhedra (disjunctive normal form).

A state formula φ of the fragment is rewritten, exactly, as ``φ ≡ ∨_j ∧_k μ_jk(x) ≥ 0``:
negations are pushed onto the linear predicates (``¬(aᵀx − b ≥ 0)`` becomes
``−aᵀx + b ≥ 0``, closed, DESIGN.md §3.2) and conjunctions distributed over disjunctions.
Because min and max distribute over each other, the robustness is preserved exactly:
``ρ_φ(x) = max_j min_k μ_jk(x)``.

Each disjunct is a :class:`Conjunction`, i.e. the polyhedron ``H^φ_j = {x : M_j x ≥ c_j}``;
the satisfaction region is ``H^φ = ∪_j H^φ_j``. The planner puts one binary choice on a
formula with more than one disjunct; the set code works with the polyhedra directly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import product

import numpy as np

from stmpc.errors import SpecError
from stmpc.spec.ast import And, Not, Or, Predicate, StateFormula, TrueFormula

MAX_DISJUNCTS = 4096


@dataclass(frozen=True, eq=False)
class Conjunction:
    """``∧_k (coeffs[k]·x − bounds[k] ≥ 0)``; ``coeffs`` has shape ``(k, n)``, ``bounds`` ``(k,)``.

    With ``k = 0`` it is ``true``.
    """

    coeffs: np.ndarray
    bounds: np.ndarray

    @property
    def n_rows(self) -> int:
        """Number of predicates in the conjunction."""
        return self.coeffs.shape[0]

    def values(self, x: np.ndarray) -> np.ndarray:
        """Predicate values ``μ_k(x)``; ``x`` of shape ``(..., n)`` gives ``(..., k)``."""
        return np.asarray(x, dtype=float) @ self.coeffs.T - self.bounds

    def robustness(self, x: np.ndarray) -> np.ndarray:
        """``min_k μ_k(x)`` (``+∞`` for ``true``); shape ``x.shape[:-1]``."""
        vals = self.values(x)
        if self.n_rows == 0:
            return np.full(vals.shape[:-1], np.inf)
        return vals.min(axis=-1)

    def as_halfspaces(self) -> tuple[np.ndarray, np.ndarray]:
        """The polyhedron as ``(H, h)``, ``{x : H x ≤ h}``, ``H = −coeffs``, ``h = −bounds``."""
        return -self.coeffs, -self.bounds


@dataclass(frozen=True, eq=False)
class Region:
    """A state formula in disjunctive normal form: the union of its :class:`Conjunction` s.

    An empty tuple of disjuncts is ``false`` (robustness −∞).
    """

    disjuncts: tuple[Conjunction, ...]
    dim: int

    @property
    def is_true(self) -> bool:
        """Whether some disjunct has no predicate (the region is the whole space)."""
        return any(d.n_rows == 0 for d in self.disjuncts)

    @property
    def is_false(self) -> bool:
        """Whether the formula has no disjunct at all."""
        return not self.disjuncts

    def robustness(self, x: np.ndarray) -> np.ndarray:
        """``ρ_φ(x) = max_j min_k μ_jk(x)`` for ``x`` of shape ``(..., n)``; shape ``(...)``."""
        x = np.asarray(x, dtype=float)
        if not self.disjuncts:
            return np.full(x.shape[:-1], -np.inf)
        return np.max([d.robustness(x) for d in self.disjuncts], axis=0)

    def holds(self, x: np.ndarray, tol: float = 0.0) -> np.ndarray | bool:
        """Closed satisfaction ``ρ_φ(x) ≥ −tol`` (predicates are closed, DESIGN.md §3.2)."""
        return self.robustness(x) >= -tol


def _nnf_dnf(formula: StateFormula, negate: bool, dim: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """DNF as a list of (coeffs, bounds) pairs, with a pending negation pushed inwards."""
    if isinstance(formula, TrueFormula):
        return [] if negate else [(np.zeros((0, dim)), np.zeros(0))]
    if isinstance(formula, Predicate):
        a = np.asarray(formula.coeffs, dtype=float)
        if a.shape != (dim,):
            raise SpecError(
                f"predicate {formula.text or formula.coeffs!r} has {a.size} coefficients, "
                f"the state has {dim}"
            )
        sign = -1.0 if negate else 1.0
        return [(sign * a[None, :], np.array([sign * formula.bound]))]
    if isinstance(formula, Not):
        return _nnf_dnf(formula.child, not negate, dim)
    if isinstance(formula, (And, Or)):
        conjunctive = isinstance(formula, And) != negate
        parts = [_nnf_dnf(child, negate, dim) for child in formula.children]
        if not conjunctive:
            return [d for part in parts for d in part]
        size = int(np.prod([len(p) for p in parts])) if parts else 1
        if size > MAX_DISJUNCTS:
            raise SpecError(
                f"state formula expands to {size} disjuncts (more than {MAX_DISJUNCTS}); "
                "simplify the Boolean structure"
            )
        out = []
        for combo in product(*parts):
            coeffs = np.vstack([c for c, _ in combo]) if combo else np.zeros((0, dim))
            bounds = np.concatenate([b for _, b in combo]) if combo else np.zeros(0)
            out.append((coeffs, bounds))
        return out
    raise SpecError(f"not a state formula: {formula!r}")


@lru_cache(maxsize=4096)
def region_of(formula: StateFormula, dim: int) -> Region:
    """The exact DNF :class:`Region` of ``formula`` over an ``dim``-dimensional state."""
    disjuncts = tuple(
        Conjunction(np.ascontiguousarray(c), np.ascontiguousarray(b))
        for c, b in _nnf_dnf(formula, False, dim)
    )
    return Region(disjuncts, dim)


