"""Condensed dynamics of Problem 1: the inputs are the only decision variables (DESIGN.md §2).

From the observed ``x_t`` the nominal states are ``x_{t+k} = Φ_k x_t + Γ_k u`` with
``u = (u_t, …, u_{T−1}) ∈ R^{N·m}``, ``N = T − t``. Every linear constraint of the problem is
then a row ``a·u ≤ p·x_t + c`` in input space; this module builds the rows that depend only on
the system and the sets (``x_{t+k} ∈ X`` for ``k = 1..N``, ``u_k ∈ U``), once per
``(scenario, t)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.geometry.polytope import HPolytope
from stmpc.problem.system import LinearSystem


def bounding_box(poly: HPolytope) -> tuple[np.ndarray, np.ndarray]:
    """The smallest box ``[lo, hi] ⊇ poly`` (``2n`` LPs through HiGHS; exact for a box).

    Unbounded directions give ``∓∞``; an empty polytope raises :class:`ValueError`.
    """
    box = _axis_box(poly)
    if box is not None:
        return box
    from scipy.optimize import linprog

    n = poly.dim
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for j in range(n):
        for sign, out in ((1.0, lo), (-1.0, hi)):
            c = np.zeros(n)
            c[j] = sign
            res = linprog(c, A_ub=poly.A, b_ub=poly.b, bounds=[(None, None)] * n, method="highs")
            if res.status == 2:
                raise ValueError("bounding_box: the polytope is empty")
            if res.status == 0:
                out[j] = sign * res.fun
    return lo, hi


def _axis_box(poly: HPolytope) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lo, hi)`` when every row of ``poly`` bounds one coordinate (then ``poly`` is that box)."""
    A, b = poly.A, poly.b
    nonzero = A != 0.0
    if A.shape[0] == 0 or not np.all(nonzero.sum(axis=1) == 1):
        return None
    n = poly.dim
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for row, bound in zip(A, b, strict=True):
        j = int(np.flatnonzero(row)[0])
        value = bound / row[j]
        if row[j] > 0:
            hi[j] = min(hi[j], value)
        else:
            lo[j] = max(lo[j], value)
    if np.any(lo > hi):
        raise ValueError("bounding_box: the box is empty")
    return lo, hi


def row_range(rows: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(min, max)`` of ``rows @ v`` over the box ``lo ≤ v ≤ hi`` (interval arithmetic).

    ``rows`` has shape ``(r, d)``, ``lo`` and ``hi`` shape ``(d,)``; returns two ``(r,)`` arrays.
    A zero coefficient never meets an infinite bound (``0·∞`` counts as 0).
    """
    pos, neg = np.maximum(rows, 0.0), np.minimum(rows, 0.0)
    with np.errstate(invalid="ignore"):
        lo_t = np.where(pos > 0, pos * lo, 0.0) + np.where(neg < 0, neg * hi, 0.0)
        hi_t = np.where(pos > 0, pos * hi, 0.0) + np.where(neg < 0, neg * lo, 0.0)
    return lo_t.sum(axis=1), hi_t.sum(axis=1)


@dataclass(frozen=True, eq=False)
class CondensedDynamics:
    """Prediction matrices and the hard input-space rows of Problem 1 at instant ``t``.

    ``phi[k]`` (``(N+1, n, n)``) and ``gamma[k]`` (``(N+1, n, N·m)``) give
    ``x_{t+k} = phi[k] x_t + gamma[k] u`` for ``k = 0..N`` (``phi[0] = I``, ``gamma[0] = 0``).
    The hard rows ``hard_A u ≤ hard_P x_t + hard_c`` (shapes ``(h, N·m)``, ``(h, n)``,
    ``(h,)``) are ``x_{t+k} ∈ X`` for ``k = 1..N`` and, when ``U`` is not a box, ``u_k ∈ U``.
    ``u_lower``/``u_upper`` (``(N·m,)``) are the bounds of the bounding box of ``U`` repeated;
    they are exactly ``U`` when ``u_is_box``. ``x_lower``/``x_upper`` bound ``X``.
    """

    t: int
    steps: int
    m: int
    phi: np.ndarray
    gamma: np.ndarray
    hard_A: np.ndarray
    hard_P: np.ndarray
    hard_c: np.ndarray
    u_lower: np.ndarray
    u_upper: np.ndarray
    u_is_box: bool
    x_lower: np.ndarray
    x_upper: np.ndarray

    @property
    def n_inputs(self) -> int:
        """Number of decision variables ``N·m``."""
        return self.gamma.shape[2]

    def states(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Nominal states ``x_t … x_T`` ``(N+1, n)`` for the flat inputs ``u`` ``(N·m,)``."""
        return self.phi @ x + self.gamma @ u


def condense(system: LinearSystem, X: HPolytope, U: HPolytope, t: int, horizon: int
             ) -> CondensedDynamics:
    """The :class:`CondensedDynamics` of Problem 1 at ``t`` (``N = horizon − t ≥ 0`` steps)."""
    N = int(horizon) - int(t)
    if N < 0:
        raise ValueError(f"instant t = {t} is past the horizon T = {horizon}")
    n, m = system.n, system.m
    phi = np.empty((N + 1, n, n))
    gamma = np.zeros((N + 1, n, N * m))
    phi[0] = np.eye(n)
    if N:
        phi[1:], gamma[1:] = system.prediction_matrices(N)
    # X rows for k = 1..N:  X.A (Φ_k x + Γ_k u) ≤ X.b
    xa = X.A
    hard_A = [np.einsum("rn,knd->krd", xa, gamma[1:]).reshape(N * xa.shape[0], N * m)]
    hard_P = [(-np.einsum("rn,knj->krj", xa, phi[1:])).reshape(N * xa.shape[0], n)]
    hard_c = [np.tile(X.b, N)]
    box = _axis_box(U)
    u_is_box = box is not None
    if box is None:
        box = bounding_box(U)
        rows = np.kron(np.eye(N), U.A).reshape(N * U.A.shape[0], N * m)
        hard_A.append(rows)
        hard_P.append(np.zeros((rows.shape[0], n)))
        hard_c.append(np.tile(U.b, N))
    x_lower, x_upper = bounding_box(X)
    return CondensedDynamics(
        t=int(t),
        steps=N,
        m=m,
        phi=phi,
        gamma=gamma,
        hard_A=np.ascontiguousarray(np.vstack(hard_A)),
        hard_P=np.ascontiguousarray(np.vstack(hard_P)),
        hard_c=np.concatenate(hard_c),
        u_lower=np.tile(box[0], N),
        u_upper=np.tile(box[1], N),
        u_is_box=u_is_box,
        x_lower=x_lower,
        x_upper=x_upper,
    )
