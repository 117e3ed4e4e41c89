"""Every failure in a set backend read the safe way, and recorded (DESIGN.md §3.1, §3.9).

An LP that ends in numerical trouble, a vertex enumeration or a hull that fails raises
:class:`~stmpc.errors.SolverError` in the backends; a set the geometry wrongly believes
unbounded raises ``ValueError``; a bug or a backend in another language can raise anything
else. :class:`SafeBackend` wraps any backend and turns *every* ``Exception`` raised inside a set
operation into the reading that can only make the controller more careful:

=================  =========================================================================
operation          reading on failure
=================  =========================================================================
``is_covered``     ``False`` — "not safe" (the trigger interval ends earlier)
``has_interior``   ``True`` — "the pieces overlap" (determinacy may fail: shorter interval)
``is_empty``       ``False`` — "not empty" (a belief piece is kept: outer approximation)
``split``          the unsplit intersection ``P ∩ C`` is kept for a cell whose interior test
                   failed (outer approximation)
``step``           the belief is enlarged to the bounding box of ``A P ⊕ {B u} ⊕ W`` from
                   support functions by LPs (``h_{AP}(±e_i) = h_P(±Aᵀe_i)``, plus ``h_W``),
                   no vertex enumeration involved: an outer approximation; if even those LPs
                   fail, the whole space (the piece can never be called safe again)
``intersection``   the stacked inequalities (no solver involved)
``contains``       ``False`` — the observation is not explained by this piece, so the closed
                   loop recovers from the observed history (DESIGN.md §3.4)
=================  =========================================================================

Every fallback is appended to :attr:`SafeBackend.faults`; the closed loop drains the list into
the run's events (kind ``numerical_fallback``), so no failure passes silently and none reaches
the user as a traceback. ``KeyboardInterrupt`` and other non-``Exception`` signals pass.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from stmpc.geometry.lp import maximize_many
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.backend import SetBackend
from stmpc.reach.fault_log import describe as _describe


def _support_lp(P: HPolytope, D: np.ndarray) -> np.ndarray:
    """``h_P(d)`` for the rows of ``D`` by LPs only (no vertices, no cdd); raises
    ``ArithmeticError`` if an LP fails, gives ``+inf`` where ``P`` is unbounded."""
    if P.vertices is not None and len(P.vertices):
        return (P.vertices @ D.T).max(axis=0)
    if P.n_constraints == 0:
        return np.full(len(D), np.inf)
    values, statuses = maximize_many(P.A, P.b, D)
    if "error" in statuses or np.any(np.isnan(values)):
        raise ArithmeticError("support LP failed")
    return values


class SafeBackend:
    """A :class:`~stmpc.reach.backend.SetBackend` that reads every failure the safe way."""

    def __init__(self, inner: SetBackend, A: np.ndarray, B: np.ndarray, W: HPolytope):
        self.inner = inner
        self.name = inner.name
        self.A, self.B, self.W = np.asarray(A, float), np.asarray(B, float), W
        self.faults: list[str] = []

    def drain_faults(self) -> list[str]:
        """The fallbacks taken since the last call (and forget them)."""
        out, self.faults = self.faults, []
        return out

    def _guard(self, operation: str, reading: str, call: Callable, fallback: Callable):
        try:
            return call()
        except Exception as exc:  # noqa: BLE001 - every failure is read the safe way
            self.faults.append(f"{operation}: {_describe(exc)}; {reading}")
            return fallback()

    def step(self, piece: HPolytope, u: np.ndarray) -> HPolytope:
        """Exact step of the inner backend, or its bounding box on failure."""
        return self._guard("step", "belief enlarged to a bounding box (outer approximation)",
                           lambda: self.inner.step(piece, u), lambda: self.outer_step(piece, u))

    def outer_step(self, piece: HPolytope, u: np.ndarray) -> HPolytope:
        """The bounding box of ``A P ⊕ {B u} ⊕ W`` by support-function LPs; the whole space
        (recorded) when even those fail or ``P`` is unbounded."""
        n = self.A.shape[0]
        eye = np.eye(n)
        directions = np.vstack([eye, -eye])
        shift = self.B @ np.asarray(u, dtype=float).reshape(-1)
        try:
            h = _support_lp(piece, directions @ self.A) + directions @ shift \
                + _support_lp(self.W, directions)
        except Exception as exc:  # noqa: BLE001
            self.faults.append(f"step: {_describe(exc)}; belief enlarged to the whole space")
            return HPolytope.whole_space(n)
        if np.any(h == -np.inf):
            return HPolytope.empty(n)
        if not np.all(np.isfinite(h)):
            self.faults.append("step: unbounded image; belief enlarged to the whole space")
            return HPolytope.whole_space(n)
        return HPolytope.box(-h[n:], h[:n])

    def split(self, piece: HPolytope, cells: Sequence[HPolytope]) -> list[HPolytope | None]:
        """Split by the inner backend; a cell whose test fails keeps ``P ∩ C``."""
        def unchecked() -> list[HPolytope | None]:
            out: list[HPolytope | None] = []
            for cell in cells:
                part = self.intersection(piece, cell)
                out.append(part if self.has_interior(part) else None)
            return out

        return self._guard("split", "intersections kept unchecked",
                           lambda: self.inner.split(piece, cells), unchecked)

    def has_interior(self, piece: HPolytope) -> bool:
        """Interior test; ``True`` on failure."""
        return bool(self._guard("has_interior", "read as True",
                                lambda: self.inner.has_interior(piece), lambda: True))

    def is_empty(self, piece: HPolytope) -> bool:
        """Emptiness test; ``False`` on failure."""
        return bool(self._guard("is_empty", "read as False",
                                lambda: self.inner.is_empty(piece), lambda: False))

    def is_covered(self, piece: HPolytope, members: Sequence[HPolytope]) -> bool:
        """Cover test; ``False`` (not safe) on failure."""
        return bool(self._guard("is_covered", "read as not covered",
                                lambda: self.inner.is_covered(piece, members), lambda: False))

    def intersection(self, first: HPolytope, second: HPolytope) -> HPolytope:
        """Intersection by the inner backend; the stacked inequalities on failure."""
        return self._guard("intersection", "stacked inequalities used",
                           lambda: self.inner.intersection(first, second),
                           lambda: HPolytope(np.vstack([first.A, second.A]),
                                             np.concatenate([first.b, second.b])))

    def contains(self, piece: HPolytope, x: np.ndarray) -> bool:
        """Point membership; ``False`` (not explained by this piece) on failure."""
        return bool(self._guard("contains", "read as not contained",
                                lambda: self.inner.contains(piece, x), lambda: False))
