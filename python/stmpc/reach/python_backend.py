"""The default set backend: exact H-polytope operations in NumPy, HiGHS and pycddlib.

Works in any state dimension and for any polytopic ``W`` (no box or 2-D assumption).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stmpc.geometry import cover, ops
from stmpc.geometry.polytope import HPolytope
from stmpc.tolerances import OBSERVATION_TOL


class PythonBackend:
    """:class:`~stmpc.reach.backend.SetBackend` on exact polytope operations.

    ``step`` maps a piece exactly: ``A P`` through the inverse of ``A`` when it is invertible
    (otherwise through vertices), then the Minkowski sum with ``{B u} ⊕ W``.
    """

    name = "python"

    def __init__(self, A: np.ndarray, B: np.ndarray, W: HPolytope, tol: float = 1e-9):
        self.A = np.asarray(A, dtype=float)
        self.B = np.asarray(B, dtype=float)
        self.W = W
        self.tol = tol

    def step(self, piece: HPolytope, u: np.ndarray) -> HPolytope:
        """``A P ⊕ {B u} ⊕ W`` (exact)."""
        shift = self.B @ np.asarray(u, dtype=float).reshape(-1)
        mapped = ops.affine_map(piece, self.A, shift)
        return ops.minkowski_sum(mapped, self.W)

    def split(self, piece: HPolytope, cells: Sequence[HPolytope]) -> list[HPolytope | None]:
        """``P ∩ C_k`` for each cell, ``None`` where it has no interior.

        When ``P`` carries its vertices two cases need no LP: every vertex inside the cell
        (``P ⊆ C_k``, the part is ``P`` itself) and every vertex beyond one facet of the cell
        (the intersection lies in a slab of width ``tol``: no interior).
        """
        out: list[HPolytope | None] = []
        V = piece.vertices
        for cell in cells:
            if V is not None and len(V) and cell.n_constraints:
                norms = np.linalg.norm(cell.A, axis=1)
                slack = (V @ cell.A.T - cell.b) / norms
                if np.all(slack <= self.tol):
                    out.append(piece)
                    continue
                if np.any(np.all(slack >= -self.tol, axis=0)):
                    out.append(None)
                    continue
            part = ops.intersection(piece, cell)
            certain = ops.overlap_certificate(piece, cell, self.tol)
            if certain is None:
                certain = ops.has_interior(part, tol=self.tol)
            out.append(part if certain else None)
        return out

    def has_interior(self, piece: HPolytope) -> bool:
        """Chebyshev radius of ``P`` above the tolerance."""
        return ops.has_interior(piece, tol=self.tol)

    def is_empty(self, piece: HPolytope) -> bool:
        """``P = ∅`` by an LP."""
        return ops.is_empty(piece, tol=self.tol)

    def is_covered(self, piece: HPolytope, members: Sequence[HPolytope]) -> bool:
        """Region-difference cover test against the union of ``members``."""
        return cover.is_covered(piece, members, tol=self.tol)

    def intersection(self, first: HPolytope, second: HPolytope) -> HPolytope:
        """Stacked inequalities of both."""
        return ops.intersection(first, second)

    def contains(self, piece: HPolytope, x: np.ndarray) -> bool:
        """``A x ≤ b + OBSERVATION_TOL`` (observations carry floating-point error; the belief
        is an outer approximation, so the outward slack is the safe reading, DESIGN.md §3.9)."""
        return bool(piece.contains(x, tol=OBSERVATION_TOL))
