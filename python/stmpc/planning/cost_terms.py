"""The quadratic cost of Problem 1 in the condensed inputs: ``J(u) = ½ uᵀHu + fᵀu + c``.

With ``x_{t+k} = Φ_k x_t + Γ_k u`` (:class:`~stmpc.planning.condensed.CondensedDynamics`),
``W_k = Q`` for ``k = 1..N−1``, ``W_N = Q + P`` (``x_N = x_T``, DESIGN.md §4; docs/DESIGN.md,
cost) and ``e_k = Φ_k x_t − r_{t+k}``::

    J = uᵀ R̄ u + Σ_k (Γ_k u + e_k)ᵀ W_k (Γ_k u + e_k)
    H = R̄ + R̄ᵀ + Σ_k Γ_kᵀ (W_k + W_kᵀ) Γ_k,   f = Σ_k Γ_kᵀ (W_k + W_kᵀ) e_k,
    c = Σ_k e_kᵀ W_k e_k,

``R̄ = blockdiag(R, …, R)``. ``H`` depends on ``t`` only (cached by the planner), ``f`` and
``c`` on ``x_t`` too (once per solve). Without state terms ``H = kron(I, R + Rᵀ)``, ``f = 0``
and ``c = 0``: the input-only Hessian the planner always used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.planning.condensed import CondensedDynamics
from stmpc.problem.cost import QuadraticInputCost


@dataclass(frozen=True, eq=False)
class QuadraticForm:
    """``J(u) = ½ uᵀHu + fᵀu + c`` over the flat inputs ``u`` ``(d,)``: ``H`` ``(d, d)``,
    ``f`` ``(d,)``, ``c`` a number."""

    H: np.ndarray
    f: np.ndarray
    c: float

    def value(self, u: np.ndarray) -> float:
        """``J(u)``."""
        u = np.asarray(u, dtype=float).reshape(-1)
        return float(0.5 * u @ self.H @ u + self.f @ u + self.c)


def input_hessian(cost: QuadraticInputCost, m: int, steps: int) -> np.ndarray:
    """``kron(I_N, R + Rᵀ)``: ``½ uᵀHu = Σ_k u_kᵀ R u_k``."""
    R = np.asarray(cost.weight(m), dtype=float)
    return np.kron(np.eye(steps), R + R.T)


def state_hessian(cost: QuadraticInputCost, dyn: CondensedDynamics) -> np.ndarray:
    """``Σ_k Γ_kᵀ (W_k + W_kᵀ) Γ_k`` ``(N·m, N·m)`` (zeros without state terms)."""
    d = dyn.n_inputs
    if not cost.has_state_terms or dyn.steps == 0:
        return np.zeros((d, d))
    n = dyn.phi.shape[1]
    W, _ = cost.state_weights(n, dyn.t, dyn.steps)
    G = dyn.gamma[1:]
    return np.einsum("kia,kij,kjb->ab", G, W + W.transpose(0, 2, 1), G)


def hessian(cost: QuadraticInputCost, dyn: CondensedDynamics) -> np.ndarray:
    """``H`` of the module docstring (the input part alone without state terms)."""
    H = input_hessian(cost, dyn.m, dyn.steps)
    if cost.has_state_terms:
        H = H + state_hessian(cost, dyn)
    return H


def linear_term(cost: QuadraticInputCost, dyn: CondensedDynamics, x: np.ndarray
                ) -> tuple[np.ndarray, float]:
    """``(f, c)`` of the module docstring at ``x_t = x`` (``(0, 0)`` without state terms)."""
    d = dyn.n_inputs
    if not cost.has_state_terms or dyn.steps == 0:
        return np.zeros(d), 0.0
    x = np.asarray(x, dtype=float).reshape(-1)
    W, r = cost.state_weights(x.size, dyn.t, dyn.steps)
    e = dyn.phi[1:] @ x - r
    f = np.einsum("kia,kij,kj->a", dyn.gamma[1:], W + W.transpose(0, 2, 1), e)
    c = float(np.einsum("ki,kij,kj->", e, W, e))
    return f, c


def quadratic_form(cost: QuadraticInputCost, dyn: CondensedDynamics, x: np.ndarray
                   ) -> QuadraticForm:
    """``J`` at ``(t, x_t = x)`` as a :class:`QuadraticForm`."""
    f, c = linear_term(cost, dyn, x)
    return QuadraticForm(hessian(cost, dyn), f, c)
