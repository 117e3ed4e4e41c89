"""Cost functions ``J(x_t, u_{t:T−1})`` of Problem 1 (paper §III), pluggable.

The default is ``Σ_k u_kᵀ R u_k`` with ``R = I`` (``Σ ||u_k||²``, DESIGN.md §4). A cost object
says whether it is a convex quadratic in the inputs (then the fast structured solver can be
used) and evaluates itself on an applied input sequence.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class QuadraticInputCost:
    """``J = Σ_k u_kᵀ R u_k`` with ``R`` symmetric positive definite, shape ``(m, m)``.

    ``R = None`` means the identity (``Σ ||u_k||²``).
    """

    R: np.ndarray | None = None
    kind: str = field(default="quadratic", init=False)

    def weight(self, m: int) -> np.ndarray:
        """``R`` as an ``(m, m)`` array."""
        return np.eye(m) if self.R is None else np.asarray(self.R, dtype=float)

    def evaluate(self, inputs: np.ndarray) -> float:
        """``Σ_k u_kᵀ R u_k`` for ``inputs`` of shape ``(k, m)``."""
        u = np.asarray(inputs, dtype=float)
        if u.size == 0:
            return 0.0
        u = u.reshape(u.shape[0], -1)
        return float(np.einsum("ki,ij,kj->", u, self.weight(u.shape[1]), u))


@dataclass(frozen=True, eq=False)
class L1InputCost:
    """``J = Σ_k Σ_j r_j |u_kj|`` with nonnegative weights ``r`` (``None``: all ones)."""

    weights: np.ndarray | None = None
    kind: str = field(default="l1", init=False)

    def weight(self, m: int) -> np.ndarray:
        """The weights ``r`` as an ``(m,)`` array."""
        return np.ones(m) if self.weights is None else np.asarray(self.weights, dtype=float)

    def evaluate(self, inputs: np.ndarray) -> float:
        """``Σ_k r·|u_k|`` for ``inputs`` of shape ``(k, m)``."""
        u = np.asarray(inputs, dtype=float)
        if u.size == 0:
            return 0.0
        u = u.reshape(u.shape[0], -1)
        return float((np.abs(u) * self.weight(u.shape[1])).sum())


Cost = QuadraticInputCost | L1InputCost
