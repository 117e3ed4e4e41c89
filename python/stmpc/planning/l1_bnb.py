"""Exact branch and bound for Problem 1 with an L1 cost ``Σ_k Σ_j r_j |u_kj|`` (DESIGN.md §2):
the disjunctive search of :mod:`stmpc.planning.bnb` with LP nodes.

Each node is the LP over ``u = u⁺ − u⁻`` (``u⁺, u⁻ ≥ 0``, the box of ``U`` split)

    min Σ w_i (u⁺_i + u⁻_i)  s.t.  A[r]·(u⁺ − u⁻) ≤ β[r] (committed rows),

exact because with ``w_i > 0`` an optimum never has both ``u⁺_i`` and ``u⁻_i`` positive (and
with ``w_i = 0`` either split is optimal); it has the rows of the QP nodes and no others
(the ``−a ≤ u ≤ a`` form adds ``2·N·m`` rows; measured ~15 % slower per node LP on the
planar family at N = 2). Each is solved by HiGHS' dual simplex, warm-started from the basis
of the previous node (:mod:`stmpc.planning.highs_adapter`). The search, its pruning and its
exactness are those of :func:`stmpc.planning.bnb.solve_bnb` without the strong-convexity
bounds (an LP has none): every child is solved when its parent is expanded, cheapest first,
and the branched disjunction is the one farthest (Euclidean row distances) from the node's
optimum (planar N = 4: 565 → 298 LPs against the first open disjunction).

When the LP separates into independent blocks (no row couples two groups of inputs: the two
axes of the planar family) each block is its own HiGHS model
(:class:`~stmpc.planning.decomposed.BlockQP`): the condensed rows are dense, so a node LP's
cost grows faster than its size (planar N = 1–3: 2.6–3.5× faster).

Measured against the SCIP path (the big-M MILP of :mod:`stmpc.planning.scip_adapter`, gap
1e-6) in ``scripts/bench.py --section planner`` (L1 rows).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from stmpc.planning.bnb import BnbOutcome, _search, cached, remember
from stmpc.planning.decomposed import BlockQP, components
from stmpc.planning.highs_adapter import RowSwitchedLP
from stmpc.planning.instance import Problem1Instance


def solve_l1_bnb(inst: Problem1Instance, weights: np.ndarray, *, gap: float = 1e-9,
                 deadline: float = float("inf")) -> BnbOutcome:
    """Minimise ``Σ_i w_i |u_i|`` over Problem 1; ``weights`` ``(m,)`` per input (``≥ 0``).

    The outcome's ``value`` is the cost and ``u`` the inputs ``(N·m,)``.
    """
    d = inst.n_vars
    w = np.tile(np.asarray(weights, dtype=float), inst.steps)
    lp, norms = _workspace(inst, w)
    return _search(lp, inst, inst.A, inst.beta, d, gap, deadline, norms, None, bounds=False)


_WORKSPACES: dict[int, tuple] = {}  # id(A) -> (weakref to A, entry); dropped with A


def _workspace(inst: Problem1Instance, w: np.ndarray
               ) -> tuple[_SplitLP | BlockQP, np.ndarray]:
    """The HiGHS model of ``(inst.A, w, box)`` kept while ``inst.A`` lives (the planner's
    cached rows): building it costs more than a few node LPs, and its last basis warm-starts
    the next call's root."""
    entry = cached(_WORKSPACES, inst.A)
    if entry is not None:
        w0, lo0, hi0, lp, norms = entry
        if (np.array_equal(w0, w) and np.array_equal(lo0, inst.u_lower)
                and np.array_equal(hi0, inst.u_upper)):
            lp.reset_count()
            return lp, norms
    groups = components(None, inst.A)
    lo, hi = inst.u_lower, inst.u_upper
    if len(groups) > 1:  # one HiGHS model per independent block (stmpc.planning.decomposed)
        lp = BlockQP(None, inst.A, lo, hi, groups, lambda cols, rows: _build(
            inst.A[np.ix_(rows, cols)], lo[cols], hi[cols], w[cols]))
    else:
        lp = _build(inst.A, lo, hi, w)
    norms = np.linalg.norm(inst.A, axis=1)  # branch on the farthest disjunction (Euclidean)
    remember(_WORKSPACES, inst.A, (w.copy(), inst.u_lower.copy(), inst.u_upper.copy(), lp, norms))
    return lp, norms


def _build(A: np.ndarray, lo: np.ndarray, hi: np.ndarray, w: np.ndarray) -> _SplitLP:
    """The node LP of the module docstring over the rows ``A`` ``(R, d)``, the box
    ``[lo, hi]`` and the weights ``w`` ``(d,)``."""
    d = A.shape[1]
    # u = u⁺ − u⁻ with u⁺, u⁻ ≥ 0 and the cost w·(u⁺ + u⁻); a box of U that excludes 0
    # fixes the sign through the bounds of u⁺, u⁻ and the rows u⁺ − u⁻ ∈ [lo, hi]
    c = np.concatenate([w, w])
    lower = np.concatenate([np.maximum(lo, 0.0), np.maximum(-hi, 0.0)])
    upper = np.concatenate([np.maximum(hi, 0.0), np.maximum(-lo, 0.0)])
    A = np.hstack([A, -A])
    straddle = (lo < 0) & (hi > 0)
    G = np.zeros((0, 2 * d))
    g = np.zeros(0)
    if not np.all(straddle):  # keep u⁺ − u⁻ within [lo, hi] where the box misses 0
        idx = np.flatnonzero(~straddle)
        eye = np.eye(d)[idx]
        G = np.vstack([np.hstack([eye, -eye]), np.hstack([-eye, eye])])
        g = np.concatenate([hi[idx], -lo[idx]])
    return _SplitLP(RowSwitchedLP(c, A, lower, upper, G, g, 2 * d), d)


class _SplitLP:
    """The LP nodes over ``(u⁺, u⁻)`` seen by the search as nodes over ``u = u⁺ − u⁻``."""

    def __init__(self, lp: RowSwitchedLP, d: int):
        self._lp = lp
        self._d = d

    @property
    def solves(self) -> int:
        return self._lp.solves

    def reset_count(self) -> None:
        self._lp.solves = 0

    def solve(self, row_upper: np.ndarray, warm: object = None):
        sol = self._lp.solve(row_upper)
        if sol.status == 1:
            return replace(sol, u=sol.u[:self._d] - sol.u[self._d:])
        return replace(sol, u=np.zeros(self._d))
