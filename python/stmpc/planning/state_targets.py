"""State targets of Problem 1 as disjunctions on the inputs (DESIGN.md §3.10).

A *state target* asks the nominal state ``x̂_{t+j}`` to lie, together with the ``j``-step
reachable set of the disturbance, inside one of several polytopes ``S_i = {y : H_i y ≤ h_i}``::

    ∨_i  x̂_{t+j} ⊕ E_j ⊆ S_i,        E_j = W ⊕ A W ⊕ … ⊕ A^{j−1} W,

which, with ``x̂_{t+j} = Φ_j x_t + Γ_j u`` (:mod:`stmpc.planning.condensed`), is the disjunction

    ∨_i  H_i Γ_j u ≤ h_i − H_i Φ_j x_t − h_{E_j}(H_i) − ε‖H_i‖,

row by row, with the support function ``h_{E_j}(a) = Σ_{i<j} h_W((A^i)ᵀ a)`` (no Minkowski sum
is formed). Only the first ``j`` inputs enter, so the rows are returned with ``j·m`` columns,
the form :func:`stmpc.planning.plan` takes in ``first_input_choices``. For ``j = 1`` and the
members of ``𝔛_{t+1}^{I'}`` this is the robust first step of DESIGN.md §3.7.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.planning.condensed import CondensedDynamics
from stmpc.tolerances import shrink_rows

InputRows = list[tuple[np.ndarray, np.ndarray]]


def disturbance_support(A: np.ndarray, W: HPolytope, directions: np.ndarray, j: int
                        ) -> np.ndarray:
    """``h_{E_j}(a) = Σ_{i<j} h_W((A^i)ᵀ a)`` for every row ``a`` of ``directions`` ``(r, n)``
    (``0`` for ``j = 0``)."""
    D = np.atleast_2d(np.asarray(directions, dtype=float))
    total = np.zeros(D.shape[0])
    power = np.eye(A.shape[0])
    for _ in range(int(j)):
        total += ops.support(W, D @ power)
        power = power @ A
    return total


def shrunk_by_reach(polytopes: Sequence[HPolytope], A: np.ndarray, W: HPolytope, j: int,
                    margin: float) -> list[HPolytope]:
    """``{y : y ⊕ E_j ⊆ S, ε deep}`` for each ``S`` (rows ``H y ≤ h − h_{E_j}(H) − ε‖H‖``);
    those left empty are dropped."""
    out = []
    for S in polytopes:
        b = shrink_rows(S.A, S.b - disturbance_support(A, W, S.A, j), margin)
        shrunk = HPolytope(S.A, b)
        if not ops.is_empty(shrunk):
            out.append(shrunk)
    return out


def target_rows(dynamics: CondensedDynamics, x: np.ndarray, j: int,
                shrunk: Sequence[HPolytope]) -> InputRows:
    """The alternatives ``(G_i, g_i)`` (``G_i`` of ``j·m`` columns) of ``x̂_{t+j} ∈ ⋃_i S'_i``
    for polytopes ``S'_i`` already shrunk by :func:`shrunk_by_reach`."""
    if not 1 <= j <= dynamics.steps:
        raise ValueError(f"j = {j} is not a step of 1..{dynamics.steps}")
    width = j * dynamics.m
    gamma = dynamics.gamma[j][:, :width]
    free = dynamics.phi[j] @ np.asarray(x, dtype=float).reshape(-1)
    return [(S.A @ gamma, S.b - S.A @ free) for S in shrunk]
