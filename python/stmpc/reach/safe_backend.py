"""Numerical failures in a set backend read the safe way, and are recorded (DESIGN.md §3.1).

An LP that ends in numerical trouble, a vertex enumeration or a hull that fails raises
:class:`~stmpc.errors.SolverError` in the backends. :class:`SafeBackend` wraps any backend and
turns such a failure into the reading that can only make the controller more careful:

=================  =========================================================================
operation          reading on failure
=================  =========================================================================
``is_covered``     ``False`` — "not safe" (the trigger interval ends earlier)
``has_interior``   ``True`` — "the pieces overlap" (determinacy may fail: shorter interval)
``is_empty``       ``False`` — "not empty" (a belief piece is kept: outer approximation)
``split``          the unsplit intersection ``P ∩ C`` is kept for a cell whose interior test
                   failed (outer approximation)
``step``           the bounding box of ``A P ⊕ {B u} ⊕ W`` from support functions
                   (``h_{AP}(±e_i) = h_P(±Aᵀe_i)``, plus ``h_W``): an outer approximation;
                   if that fails too, the error propagates and the trigger procedure stops
``contains``       no LP involved
=================  =========================================================================

Every fallback is appended to :attr:`SafeBackend.faults`; the closed loop drains the list into
the run's events (kind ``numerical_fallback``), so no failure passes silently.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.backend import SetBackend


class SafeBackend:
    """A :class:`~stmpc.reach.backend.SetBackend` that reads solver failures the safe way."""

    def __init__(self, inner: SetBackend, A: np.ndarray, B: np.ndarray, W: HPolytope):
        self.inner = inner
        self.name = inner.name
        self.A, self.B, self.W = np.asarray(A, float), np.asarray(B, float), W
        self.faults: list[str] = []

    def drain_faults(self) -> list[str]:
        """The fallbacks taken since the last call (and forget them)."""
        out, self.faults = self.faults, []
        return out

    def step(self, piece: HPolytope, u: np.ndarray) -> HPolytope:
        """Exact step of the inner backend, or its bounding box on failure."""
        try:
            return self.inner.step(piece, u)
        except SolverError as exc:
            self.faults.append(f"step: {exc}; bounding box used (outer approximation)")
            n = self.A.shape[0]
            eye = np.eye(n)
            directions = np.vstack([eye, -eye])
            shift = self.B @ np.asarray(u, dtype=float).reshape(-1)
            h = ops.support(piece, directions @ self.A) + directions @ shift \
                + ops.support(self.W, directions)
            return HPolytope(directions, h)

    def split(self, piece: HPolytope, cells: Sequence[HPolytope]) -> list[HPolytope | None]:
        """Split by the inner backend; a cell whose test fails keeps ``P ∩ C``."""
        try:
            return self.inner.split(piece, cells)
        except SolverError as exc:
            self.faults.append(f"split: {exc}; intersections kept unchecked")
            out: list[HPolytope | None] = []
            for cell in cells:
                part = self.inner.intersection(piece, cell)
                try:
                    keep = self.inner.has_interior(part)
                except SolverError:
                    keep = True
                out.append(part if keep else None)
            return out

    def has_interior(self, piece: HPolytope) -> bool:
        """Interior test; ``True`` on failure."""
        try:
            return self.inner.has_interior(piece)
        except SolverError as exc:
            self.faults.append(f"has_interior: {exc}; read as True")
            return True

    def is_empty(self, piece: HPolytope) -> bool:
        """Emptiness test; ``False`` on failure."""
        try:
            return self.inner.is_empty(piece)
        except SolverError as exc:
            self.faults.append(f"is_empty: {exc}; read as False")
            return False

    def is_covered(self, piece: HPolytope, members: Sequence[HPolytope]) -> bool:
        """Cover test; ``False`` (not safe) on failure."""
        try:
            return self.inner.is_covered(piece, members)
        except SolverError as exc:
            self.faults.append(f"is_covered: {exc}; read as not covered")
            return False

    def intersection(self, first: HPolytope, second: HPolytope) -> HPolytope:
        """Stacked inequalities (no solver involved)."""
        return self.inner.intersection(first, second)

    def contains(self, piece: HPolytope, x: np.ndarray) -> bool:
        """Point membership (no solver involved)."""
        return self.inner.contains(piece, x)
