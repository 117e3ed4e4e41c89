"""H-polytopes ``{x : A x ≤ b}``: the one set representation shared by every module.

Only data and cheap NumPy operations live here; operations that need an LP or a vertex/facet
conversion live in :mod:`stmpc.geometry.ops` (HiGHS, pycddlib).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class HPolytope:
    """The polyhedron ``{x ∈ Rⁿ : A x ≤ b}``; ``A`` has shape ``(m, n)``, ``b`` shape ``(m,)``.

    Compact in every use the project makes of it (X, U, W, beliefs, feasible sets are bounded).

    ``vertices`` is an optional companion V-representation, shape ``(k, n)``: when given, the
    polytope must be bounded and equal to the convex hull of these points, every one of which
    lies in it (all vertices are included; a few non-extreme boundary points are tolerated;
    ``k = 0`` means empty). Operations in :mod:`stmpc.geometry.ops` use it instead of LPs or a
    vertex enumeration and attach it to their results when they get it for free; it is
    read-only and never computed implicitly (``ops.with_vertices`` computes it on demand).
    """

    A: np.ndarray
    b: np.ndarray
    vertices: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        b = np.asarray(self.b, dtype=float).reshape(-1)
        if A.shape[0] != b.shape[0]:
            raise ValueError(f"HPolytope: A has {A.shape[0]} rows but b has {b.shape[0]}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)
        if self.vertices is not None:
            V = np.array(self.vertices, dtype=float).reshape(-1, A.shape[1])
            V.flags.writeable = False
            object.__setattr__(self, "vertices", V)

    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return self.A.shape[1]

    @property
    def n_constraints(self) -> int:
        """Number of inequalities ``m``."""
        return self.A.shape[0]

    @classmethod
    def box(cls, lower: np.ndarray, upper: np.ndarray) -> HPolytope:
        """The box ``{x : lower ≤ x ≤ upper}``; up to 8 dimensions its corners come cached."""
        lower = np.asarray(lower, dtype=float).reshape(-1)
        upper = np.asarray(upper, dtype=float).reshape(-1)
        n = lower.size
        eye = np.eye(n)
        corners = None
        if n <= 8 and np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)):
            if np.any(lower > upper):
                corners = np.zeros((0, n))
            else:  # one corner per distinct choice of side (a flat side gives one)
                sides = [(lo,) if lo == hi else (lo, hi) for lo, hi in zip(lower, upper,
                                                                         strict=True)]
                corners = np.array(np.meshgrid(*sides, indexing="ij")).reshape(n, -1).T
        return cls(np.vstack([eye, -eye]), np.concatenate([upper, -lower]), vertices=corners)

    @classmethod
    def empty(cls, n: int) -> HPolytope:
        """The empty set of ``Rⁿ``, as ``x₁ ≤ −1`` and ``−x₁ ≤ −1`` (unit rows, no zero row)."""
        A = np.zeros((2, n))
        A[0, 0], A[1, 0] = 1.0, -1.0
        return cls(A, np.array([-1.0, -1.0]), vertices=np.zeros((0, n)))

    @classmethod
    def whole_space(cls, n: int) -> HPolytope:
        """``Rⁿ`` (no constraint)."""
        return cls(np.zeros((0, n)), np.zeros(0))

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> np.ndarray | bool:
        """Whether ``A x ≤ b + tol`` for points ``x`` of shape ``(n,)`` or ``(k, n)``."""
        x = np.asarray(x, dtype=float)
        if self.n_constraints == 0:
            return np.ones(x.shape[:-1], dtype=bool) if x.ndim > 1 else True
        slack = x @ self.A.T - self.b
        return np.all(slack <= tol, axis=-1)

    def intersect(self, other: HPolytope) -> HPolytope:
        """``self ∩ other`` (stacked inequalities, no redundancy removal)."""
        return HPolytope(np.vstack([self.A, other.A]), np.concatenate([self.b, other.b]))

    def to_dict(self) -> dict[str, list]:
        """JSON-friendly ``{"A": …, "b": …}``."""
        return {"A": self.A.tolist(), "b": self.b.tolist()}
