"""The set backend: every set operation the self-triggered controller needs (DESIGN.md §2, §5).

The contract is :class:`SetBackend`. Beliefs, the trigger-time procedure and the closed loop
are written once, in Python, over this protocol; a backend only supplies the geometry. Sets
cross the interface as :class:`~stmpc.geometry.polytope.HPolytope` — a named pair of NumPy
arrays ``(A, b)`` for ``{x : A x ≤ b}`` — and nothing else, so a backend in another language
(the Julia one on LazySets.jl) can implement it through plain arrays.

Approximation directions (DESIGN.md §3.1): :meth:`SetBackend.step` and :meth:`SetBackend.split`
must return *outer* approximations (here: exact results) of the true sets; :meth:`is_covered`
must never answer ``True`` for a set that is not covered (a numerical failure reads as
``False``, "not safe"), and :meth:`has_interior` must never answer ``False`` for a pair of
beliefs that overlap with positive measure (a failure reads as ``True``, "overlap", which can
only shorten a trigger interval).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from stmpc.geometry.polytope import HPolytope


@runtime_checkable
class SetBackend(Protocol):
    """Set operations on H-polytopes for one linear system ``x⁺ = A x + B u + w``, ``w ∈ W``.

    A backend is created for a system with :func:`stmpc.reach.backends.make_backend`; all its
    methods are pure functions of their arguments and the system.
    """

    name: str

    def step(self, piece: HPolytope, u: np.ndarray) -> HPolytope:
        """One-step prediction ``A P ⊕ {B u} ⊕ W`` of a piece ``P`` (exact, paper Def. 3)."""
        ...

    def split(self, piece: HPolytope, cells: Sequence[HPolytope]) -> list[HPolytope | None]:
        """``[P ∩ C_k for each cell C_k]``, with ``None`` where the intersection has no interior.

        The cells are the polyhedra where ``update_t`` takes one value (DESIGN.md §1, §3.2);
        boundaries are shared, so dropping measure-zero intersections loses no state that can
        be told apart (the boundary belongs to a neighbouring full-dimensional cell).
        """
        ...

    def has_interior(self, piece: HPolytope) -> bool:
        """Whether ``P`` has a nonempty interior (Chebyshev radius > tolerance)."""
        ...

    def is_empty(self, piece: HPolytope) -> bool:
        """Whether ``P = ∅``."""
        ...

    def is_covered(self, piece: HPolytope, members: Sequence[HPolytope]) -> bool:
        """Exact cover test ``P ⊆ ∪_j S_j`` up to measure zero (safety, DESIGN.md §3.1)."""
        ...

    def intersection(self, first: HPolytope, second: HPolytope) -> HPolytope:
        """``P ∩ Q`` (for determinacy: overlapping pieces must agree on ``update``)."""
        ...

    def contains(self, piece: HPolytope, x: np.ndarray) -> bool:
        """Whether the observed state ``x`` lies in ``P`` (with a small tolerance; refinement)."""
        ...
