"""Lower bounds on a child LP from its parent's optimal basis, without solving it (the
Driebeek–Tomlin penalties of one dual simplex step; docs/DESIGN.md, planner, "L1 costs").

Let ``z*`` be an optimal vertex of ``min cᵀz`` s.t. ``lower ≤ z ≤ upper``, ``A z ≤ b``, and
``N`` its ``n`` nonbasic constraints (a column at one of its bounds, a row at its upper
bound), linearly independent and tight at ``z*``. Written as ``m_jᵀ(z − z*) ≥ 0`` (``m_j``
is ``±e_j`` for a column at its lower/upper bound, ``−a_i`` for a row), they give ``M``
``(n, n)`` and the cone ``z = z* + M⁻¹x``, ``x ≥ 0``; a column's ``x_j`` is at most its
range ``upper_j − lower_j``. Every point of the LP's feasible set lies in

    K = {z* + M⁻¹x : 0 ≤ x ≤ range}

since every constraint of ``K`` is a constraint of the LP. On ``K`` the objective is
``v + dᵀx`` with ``d = (M⁻¹)ᵀc ≥ 0`` (the reduced costs: dual feasibility of the optimal
basis). A child adds a row ``aᵀz ≤ β`` violated by ``δ = aᵀz* − β > 0``; in ``K`` it reads
``gᵀx ≥ δ`` with ``g = −(M⁻¹)ᵀa``, and the least cost of that on ``K``,

    p(a, β) = min dᵀx  s.t.  gᵀx ≥ δ,  0 ≤ x ≤ range

(a continuous knapsack: fill by increasing ``d_j / g_j`` over ``g_j > 0``; ``+∞`` when
``Σ_{g_j > 0} g_j·range_j < δ``), bounds the child's optimum: ``v_child ≥ v + p``. A child
adding several rows is bounded by the largest ``p`` of its rows (each alone relaxes it).

Floating point: ``g_j`` within ``EPS_G`` (relative) of 0 counts as ``EPS_G`` (a cheaper,
never dearer, move: the bound only weakens), negative reduced costs within ``DUAL_TOL`` are
taken as 0 and a basis with a larger one gives no cone; the search prunes with a margin
(:data:`PRUNE_TOL`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EPS_G = 1e-9
"""Relative size below which a cone coefficient ``g_j`` is treated as ``EPS_G`` (scaled by
``‖a‖·max|M⁻¹|``)."""

DUAL_TOL = 1e-6
"""A reduced cost below ``−DUAL_TOL`` (relative to ``max |c|``) means the basis is not dual
feasible: no cone."""

PRUNE_TOL = 1e-7
"""A child is pruned when ``v + p − PRUNE_TOL·max(1, |v + p|)`` reaches the search's limit."""


@dataclass(frozen=True)
class VertexCone:
    """The cone ``K`` of the module docstring at ``z`` ``(n,)``: ``inv = M⁻¹`` ``(n, n)``
    (column ``j`` the move of ``x_j``), ``d`` ``(n,)`` the reduced costs (``≥ 0``),
    ``reach`` ``(n,)`` the ranges of ``x`` (``+∞`` for a row)."""

    z: np.ndarray
    inv: np.ndarray
    d: np.ndarray
    reach: np.ndarray

    def penalty(self, rows: np.ndarray, rhs: np.ndarray) -> float:
        """``max_r p(rows[r], rhs[r])`` over the rows ``rows`` ``(k, n)`` ``≤ rhs`` ``(k,)``
        (0 when ``z`` satisfies them all, ``+∞`` when one cannot be met in ``K``)."""
        pen = self.penalties(rows, rhs)
        return float(pen.max()) if pen.size else 0.0

    def penalties(self, rows: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """``p(rows[r], rhs[r])`` for each row of ``rows`` ``(k, n)`` (0 for a row ``z``
        satisfies), shape ``(k,)``: the knapsacks of the module docstring side by side."""
        out = np.zeros(rows.shape[0])
        delta = rows @ self.z - rhs
        hit = np.flatnonzero(delta > 0.0)
        if hit.size:
            out[hit] = _knapsacks(self.d, self._coefficients(rows[hit]), self.reach,
                                  delta[hit])
        return out

    def _coefficients(self, rows: np.ndarray) -> np.ndarray:
        """``g = −(M⁻¹)ᵀa`` per row ``(k, n)``, those within ``EPS_G`` of 0 set to it."""
        g = -(rows @ self.inv)
        eps = EPS_G * max(1.0, float(np.abs(self.inv).max())) * np.maximum(
            np.abs(rows).sum(axis=1), 1.0)[:, None]
        return np.where(g > -eps, np.maximum(g, eps), g)


def _knapsacks(d: np.ndarray, g: np.ndarray, reach: np.ndarray, delta: np.ndarray
               ) -> np.ndarray:
    """``min dᵀx`` s.t. ``g[r]ᵀx ≥ delta[r]``, ``0 ≤ x ≤ reach`` for each row ``r`` of ``g``
    ``(k, n)`` (``d ≥ 0``, ``delta > 0``): the items with ``g_j > 0`` by increasing
    ``d_j / g_j``; ``+∞`` where they cannot reach ``delta[r]``."""
    pos = g > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(pos, d / np.where(pos, g, 1.0), np.inf)
    order = np.argsort(ratio, axis=1, kind="stable")
    gs = np.take_along_axis(np.where(pos, g, 0.0), order, axis=1)
    ds, rs = d[order], reach[order]
    finite = np.isfinite(rs)
    gain = np.where(gs > 0.0, np.where(finite, gs * np.where(finite, rs, 0.0), np.inf), 0.0)
    cum = np.cumsum(gain, axis=1)
    cost = np.cumsum(np.where(finite, ds * np.where(finite, rs, 0.0), 0.0), axis=1)
    reached = cum >= delta[:, None]
    k = np.argmax(reached, axis=1)
    idx = np.arange(g.shape[0])
    prev = k - 1
    before = np.where(k > 0, cost[idx, np.maximum(prev, 0)], 0.0)
    left = delta - np.where(k > 0, cum[idx, np.maximum(prev, 0)], 0.0)
    last = gs[idx, k]
    with np.errstate(divide="ignore", invalid="ignore"):
        pen = before + np.maximum(left, 0.0) * ds[idx, k] / np.where(last > 0, last, 1.0)
    return np.where(reached[:, -1] if g.shape[1] else False, pen, np.inf)


def _knapsack(d: np.ndarray, g: np.ndarray, reach: np.ndarray, delta: float) -> float:
    """One knapsack of :func:`_knapsacks`, item by item (the reference in the tests)."""
    pos = g > 0.0
    if not pos.any():
        return np.inf
    gp, dp, rp = g[pos], d[pos], reach[pos]
    order = np.argsort(dp / gp, kind="stable")
    gp, dp, rp = gp[order], dp[order], rp[order]
    gain = np.cumsum(gp * rp)  # +∞ from the first row (unbounded range) on
    k = int(np.searchsorted(gain, delta))
    if k == gain.shape[0]:
        return np.inf
    before = float(np.dot(dp[:k], rp[:k])) if k else 0.0
    left = delta - (float(gain[k - 1]) if k else 0.0)
    return before + max(left, 0.0) * float(dp[k] / gp[k])


def vertex_cone(c: np.ndarray, lower: np.ndarray, upper: np.ndarray, rows: np.ndarray,
                z: np.ndarray, nonbasic_cols: np.ndarray, nonbasic_rows: np.ndarray
                ) -> VertexCone | None:
    """The cone at the vertex ``z`` ``(n,)`` of ``min cᵀz`` over ``[lower, upper]`` and the
    rows ``rows`` ``(q, n)`` (each ``≤`` its bound), with the nonbasic columns
    ``nonbasic_cols`` (at the bound nearer ``z``) and the nonbasic rows ``nonbasic_rows``
    (indices into ``rows``, at their upper bound). ``None`` when they are not ``n``
    independent constraints or the basis is not dual feasible."""
    n = z.shape[0]
    k = nonbasic_cols.shape[0]
    if k + nonbasic_rows.shape[0] != n:
        return None
    # M = [S·E_C; −A_N] (S the signs of the nonbasic columns C, A_N the nonbasic rows);
    # with F the basic columns and B = A_N[:, F], M⁻¹ has rows C: [S, 0] and
    # rows F: [−B⁻¹ A_N[:, C] S, −B⁻¹], so only B (as many rows as basic columns) is inverted
    at_upper = np.abs(z[nonbasic_cols] - upper[nonbasic_cols]) < np.abs(
        z[nonbasic_cols] - lower[nonbasic_cols])
    sign = np.where(at_upper, -1.0, 1.0)
    basic = np.ones(n, dtype=bool)
    basic[nonbasic_cols] = False
    free = np.flatnonzero(basic)
    A_N = rows[nonbasic_rows]
    inv = np.zeros((n, n))
    inv[nonbasic_cols, np.arange(k)] = sign
    if free.size:
        try:
            B_inv = np.linalg.inv(A_N[:, free])
        except np.linalg.LinAlgError:
            return None
        inv[free, :k] = -B_inv @ (A_N[:, nonbasic_cols] * sign)
        inv[free, k:] = -B_inv
    if not np.all(np.isfinite(inv)):
        return None
    d = c @ inv
    if d.size and d.min() < -DUAL_TOL * max(1.0, float(np.abs(c).max())):
        return None
    reach = np.full(n, np.inf)
    reach[:k] = upper[nonbasic_cols] - lower[nonbasic_cols]
    return VertexCone(z.copy(), inv, np.maximum(d, 0.0), reach)
