"""Exact branch and bound for Problem 1 with an L1 cost ``Σ_k Σ_j r_j |u_kj|`` (DESIGN.md §2):
the disjunctive search of :mod:`stmpc.planning.bnb` with LP nodes.

Each node is the LP over ``u = u⁺ − u⁻`` (``u⁺, u⁻ ≥ 0``, the box of ``U`` split)

    min Σ w_i (u⁺_i + u⁻_i)  s.t.  A[r]·(u⁺ − u⁻) ≤ β[r] (committed rows),

exact because with ``w_i > 0`` an optimum never has both ``u⁺_i`` and ``u⁻_i`` positive (and
with ``w_i = 0`` either split is optimal); it has the rows of the QP nodes and no others
(the ``−a ≤ u ≤ a`` form adds ``2·N·m`` rows; measured ~15 % slower per node LP on the
planar family at N = 2). Each is solved by HiGHS' dual simplex, warm-started from the basis
of the previous node, with a row in the HiGHS model only once an optimum has violated it
(:class:`~stmpc.planning.highs_adapter.RowSwitchedLP`, ``lazy``). When the LP separates into
independent blocks (no row couples two groups of inputs: the two axes of the planar family)
each block is its own HiGHS model (:class:`LPNodes`): the condensed rows are dense, so a node
LP's cost grows faster than its size.

Bounds without LPs (docs/DESIGN.md, planner, "L1 costs"): at a node's optimal basis the cone
of :mod:`stmpc.planning.vertex_cone` bounds, for every alternative ``j`` of every open
disjunction, the LP value of the node with ``j`` added, ``v + p_j`` (per block, summed;
``+∞`` proves it infeasible). Every completion of the node meets each open disjunction
through one of its alternatives, so

* node bound ``v + max_D min_{j∈D} p_j`` over the open disjunctions ``D``: the node is
  pruned without a child LP when it reaches the incumbent;
* child bound (alternative ``j`` of the branched ``D``) ``v + max(p_j, max_{D'≠D} min p)``;

and, since the blocks are independent, the same taken block by block and summed over the
blocks (``v + Σ_b max_D min_j p_jb``, ``v + Σ_b max(p_jb, max_{D'≠D} min p_b)``), the larger
of the two kept (planar N = 4: 157 → 146 LPs).

The search branches on the open disjunction with the largest ``min_j p_j`` (the dearest) and
pushes its children unsolved with their bounds, the cheapest popped first (depth first); a
child is solved when popped if its bound is still below the incumbent (:data:`LAZY`). A block
whose new rows already hold at the parent's optimum keeps the parent's block solution, and a
child's block solves stop once the blocks solved plus the others' cone bounds reach the
incumbent (the block with the largest penalty solved first). The drone at T = 80 finds its
optimum in 6 LPs this way, against 32 when every child is solved at its parent's expansion.

Measured against the search before these bounds (every child solved, farthest disjunction by
Euclidean row distance, every row in the HiGHS model), same optima: planar N = 4 569 → ~148
LPs, the drone at T = 80 163 → 6 (``scripts/bench.py --section planner``, L1 rows, against
the SCIP path: the big-M MILP of :mod:`stmpc.planning.scip_adapter`, gap 1e-6).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stmpc.planning.bnb import (
    BnbOutcome,
    _Checker,
    _distances,
    cached,
    remember,
    search_outcome,
)
from stmpc.planning.daqp_adapter import QPSolution
from stmpc.planning.decomposed import components
from stmpc.planning.highs_adapter import RowSwitchedLP
from stmpc.planning.instance import Problem1Instance
from stmpc.planning.vertex_cone import PRUNE_TOL, VertexCone


def solve_l1_bnb(inst: Problem1Instance, weights: np.ndarray, *, gap: float = 1e-9,
                 deadline: float = float("inf"), penalties: bool = True) -> BnbOutcome:
    """Minimise ``Σ_i w_i |u_i|`` over Problem 1; ``weights`` ``(m,)`` per input (``≥ 0``).

    The outcome's ``value`` is the cost and ``u`` the inputs ``(N·m,)``. ``penalties``:
    prune children by the cone bounds of :mod:`stmpc.planning.vertex_cone` (the answer is
    the same without them, only slower).
    """
    w = np.tile(np.asarray(weights, dtype=float), inst.steps)
    nodes, norms = _workspace(inst, w)
    return _search(nodes, inst, gap, deadline, norms, penalties)


_WORKSPACES: dict[int, tuple] = {}  # id(A) -> (weakref to A, entry); dropped with A


def _workspace(inst: Problem1Instance, w: np.ndarray) -> tuple[LPNodes, np.ndarray]:
    """The HiGHS models of ``(inst.A, w, box)`` kept while ``inst.A`` lives (the planner's
    cached rows): building them costs more than a few node LPs, and their last bases
    warm-start the next call's root."""
    entry = cached(_WORKSPACES, inst.A)
    if entry is not None:
        w0, lo0, hi0, nodes, norms = entry
        if (np.array_equal(w0, w) and np.array_equal(lo0, inst.u_lower)
                and np.array_equal(hi0, inst.u_upper)):
            nodes.solves = 0
            return nodes, norms
    nodes = LPNodes(inst.A, inst.u_lower, inst.u_upper, w)
    norms = np.linalg.norm(inst.A, axis=1)  # branch on the farthest disjunction (Euclidean)
    remember(_WORKSPACES, inst.A, (w.copy(), inst.u_lower.copy(), inst.u_upper.copy(), nodes,
                                   norms))
    return nodes, norms


def _build(A: np.ndarray, lo: np.ndarray, hi: np.ndarray, w: np.ndarray,
           lazy: bool = True) -> _SplitLP:
    """The node LP of the module docstring over the rows ``A`` ``(R, d)``, the box
    ``[lo, hi]`` and the weights ``w`` ``(d,)``; ``lazy``: rows enter the HiGHS model once
    violated (:class:`~stmpc.planning.highs_adapter.RowSwitchedLP`)."""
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
    return _SplitLP(RowSwitchedLP(c, A, lower, upper, G, g, 2 * d, lazy), d)


class _SplitLP:
    """The LP nodes over ``(u⁺, u⁻)`` seen by the search as nodes over ``u = u⁺ − u⁻``."""

    def __init__(self, lp: RowSwitchedLP, d: int):
        self._lp = lp
        self._d = d
        self.z = np.zeros(2 * d)  # the split optimum of the last feasible solve

    @property
    def solves(self) -> int:
        return self._lp.solves

    def reset_count(self) -> None:
        self._lp.solves = 0

    def solve(self, row_upper: np.ndarray, warm: object = None) -> QPSolution:
        sol = self._lp.solve(row_upper)
        if sol.status == 1:
            self.z = sol.u
            return QPSolution(1, sol.u[:self._d] - sol.u[self._d:], sol.value)
        return QPSolution(sol.status, np.zeros(self._d), sol.value)

    def basis(self) -> np.ndarray:
        """The last solve's basis (:meth:`RowSwitchedLP.basis`)."""
        return self._lp.basis()

    def cone(self, z: np.ndarray, row_upper: np.ndarray, basic: np.ndarray
             ) -> VertexCone | None:
        """The cone over ``(u⁺, u⁻)`` at the split optimum ``z`` (:meth:`RowSwitchedLP.cone`);
        a row ``a·u ≤ β`` is ``[a, −a]·z ≤ β`` there."""
        return self._lp.cone(z, row_upper, basic)


@dataclass
class _Node:
    """A solved node: ``value``, ``u`` ``(d,)`` and, per block, what its cone needs (the
    block's split optimum, its row bounds and nonbasic set) and its value (``values``);
    ``cones`` is filled on demand."""

    value: float
    u: np.ndarray
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
    values: np.ndarray
    cones: list[VertexCone | None] | None = field(default=None)
    slack: np.ndarray | None = field(default=None)


class LPNodes:
    """The node LPs of the search over the rows ``A`` ``(R, d)``, the box ``[lo, hi]`` and the
    weights ``w`` ``(d,)``: one HiGHS model per independent block
    (:func:`stmpc.planning.decomposed.components`), a node infeasible when one block is
    (tried first where the last infeasible node failed), its value the sum of the blocks'.
    A row that no input moves goes to the first block. ``solves`` counts nodes."""

    def __init__(self, A: np.ndarray, lo: np.ndarray, hi: np.ndarray, w: np.ndarray):
        d = A.shape[1]
        groups = components(None, A)
        owner = np.zeros(A.shape[0], dtype=np.int64)
        nonzero = A != 0.0
        for g, cols in enumerate(groups):
            owner[nonzero[:, cols].any(axis=1)] = g
        self._d = d
        self._owner = owner
        self._local = np.zeros(A.shape[0], dtype=np.int64)  # a row's index in its block
        self._blocks = []
        for g, cols in enumerate(groups):
            rows = np.flatnonzero(owner == g)
            self._local[rows] = np.arange(rows.shape[0])
            sub = A[np.ix_(rows, cols)]
            self._blocks.append((cols, rows, np.hstack([sub, -sub]),
                                 _build(sub, lo[cols], hi[cols], w[cols])))
        self._first = 0
        self.solves = 0

    @property
    def n_blocks(self) -> int:
        """Number of independent blocks."""
        return len(self._blocks)

    def owners(self, rows: np.ndarray) -> np.ndarray:
        """The block of each row of ``A`` in ``rows``."""
        return self._owner[rows]

    def solve(self, row_upper: np.ndarray, parent: _Node | None = None,
              changed: np.ndarray | None = None, low: np.ndarray | None = None,
              limit: float = np.inf) -> _Node | None:
        """The node with ``A z ≤ row_upper`` (``+∞`` switches a row off); ``None`` when
        infeasible, or when the blocks solved so far plus ``low`` (lower bounds on the
        values of the others, one per block) reach ``limit``. With ``parent`` (a node whose
        rows are a subset of these) and ``changed`` (a flag per block), a block not flagged
        keeps the parent's solution unsolved: its new rows hold there, so it is still the
        block's optimum."""
        self.solves += 1
        n = len(self._blocks)
        u = np.empty(self._d)
        values = np.zeros(n) if low is None else low.copy()
        parts: list = [None] * n
        order = [(self._first + step) % n for step in range(n)]
        if parent is not None:  # the blocks kept first, then those to solve
            todo = [g for g in order if changed[g]]
            if low is not None and DEAREST_FIRST:
                rise = low - parent.values
                todo.sort(key=lambda g: -rise[g])
            order = [g for g in order if not changed[g]] + todo
        for g in order:
            cols, rows, _, lp = self._blocks[g]
            upper = row_upper[rows]
            if parent is not None and not changed[g]:
                z, _, basis = parent.parts[g]
                u[cols] = parent.u[cols]
                values[g] = parent.values[g]
                parts[g] = (z, upper, basis)
                continue
            if low is not None and _beyond(float(values.sum()), limit):
                return None
            sol = lp.solve(upper)
            if sol.status != 1:
                self._first = g
                return None
            u[cols] = sol.u
            values[g] = sol.value
            parts[g] = (lp.z, upper, lp.basis())
        return _Node(float(values.sum()), u, parts, values)

    def layout(self, alternatives: list[np.ndarray]) -> list[tuple]:
        """Per block, the rows of ``alternatives`` (indices into ``A``) that it owns, in
        order: ``(rows, split rows, alternative of each, first row of each alternative
        present, those alternatives)``; :meth:`penalties` takes it."""
        rows = np.concatenate(alternatives)
        alt = np.repeat(np.arange(len(alternatives)), [r.shape[0] for r in alternatives])
        owner = self._owner[rows]
        out = []
        for g in range(len(self._blocks)):
            mine = owner == g
            r, a = rows[mine], alt[mine]
            start = np.flatnonzero(np.r_[True, a[1:] != a[:-1]]) if a.size else a
            out.append((r, self._blocks[g][2][self._local[r]], a, start, a[start]))
        return out

    def penalties(self, node: _Node, layout: list[tuple], n_alts: int, beta: np.ndarray,
                  score: np.ndarray | None = None, keep: int = 0) -> np.ndarray:
        """Lower bounds on ``v_child − node.value`` for the ``n_alts`` children that add the
        rows of each alternative of ``layout`` (:meth:`layout`; bounds ``beta``): per block
        the largest cone penalty of the alternative's rows there
        (:mod:`stmpc.planning.vertex_cone`), summed over the blocks (independent); ``+∞``
        proves the child infeasible; shape ``(blocks, n_alts)``, the sum over the blocks
        bounds the child. With ``keep > 0`` only the ``keep`` rows of highest
        ``score`` ``(R,)`` per alternative and block are bounded (a weaker bound, still a
        bound, on fewer rows)."""
        if node.cones is None:
            node.cones = [lp.cone(*part) for (_, _, _, lp), part in
                          zip(self._blocks, node.parts, strict=True)]
        per_block = np.zeros((len(self._blocks), n_alts))
        for total, cone, (rows, split, alt, start, present) in zip(
                per_block, node.cones, layout, strict=True):
            if cone is None or not rows.size:
                continue
            if keep and rows.shape[0] > keep * present.shape[0]:
                # the first `keep` rows of each alternative by decreasing score
                order = np.lexsort((-score[rows], alt))
                rank = np.arange(rows.shape[0]) - np.repeat(start, np.diff(np.r_[
                    start, rows.shape[0]]))
                sel = np.sort(order[rank < keep])
                pen = cone.penalties(split[sel], beta[rows[sel]])
                worst = np.zeros(n_alts)
                np.maximum.at(worst, alt[sel], pen)
                total += worst
                continue
            pen = cone.penalties(split, beta[rows])
            total[present] += np.maximum.reduceat(pen, start)
        return per_block


def _search(nodes: LPNodes, inst: Problem1Instance, gap: float, deadline: float,
            norms: np.ndarray, penalties: bool) -> BnbOutcome:
    """Depth-first branch and bound of the module docstring: every child is bounded by the
    cone penalty of its rows from its parent's basis and solved at once unless the bound
    prunes it; children are pushed with their LP values, the cheapest popped first."""
    from stmpc.planning import bnb

    A, beta, d = inst.A, inst.beta, inst.n_vars
    check = _Checker(inst.tree, A, beta)
    inf_rows = np.full(A.shape[0], np.inf)
    inv_norms = 1.0 / np.where(norms > 0, norms, 1.0)

    def cut(best: float) -> float:
        return best - gap * abs(best) if best < np.inf else np.inf

    mask0 = np.zeros(A.shape[0], dtype=bool)
    mask0[inst.base_rows] = True
    root = nodes.solve(np.where(mask0, beta, inf_rows))
    if root is None:
        return BnbOutcome("infeasible", np.zeros(d), float("nan"), nodes.solves, float("nan"))
    best_u, best = None, np.inf
    limit = np.inf
    layouts: dict[tuple[int, ...], tuple] = {}  # open disjunctions -> rows by block
    # entries (bound, mask, pending, node or None (unsolved), (parent, blocks changed))
    stack = [(root.value, mask0, tuple(inst.tree.root), root, None)]
    timed_out = False
    while stack:
        if bnb._clock() > deadline:
            timed_out = True
            break
        bound, mask, pending, node, origin = stack.pop()
        if _beyond(bound, limit):
            continue
        if node is None:
            node = nodes.solve(np.where(mask, beta, inf_rows), *origin, limit)
            if node is None or node.value >= limit:
                continue
        slack = A @ node.u - beta if node.slack is None else node.slack
        disj_ok = check.satisfied_slack(slack)
        open_ = [p for p in pending if not disj_ok[p]]
        if not open_:
            if node.value < best:
                best, best_u = node.value, node.u
                limit = cut(best)
            continue
        if penalties:  # cone bounds of every alternative of every open disjunction
            key = tuple(open_)
            if key not in layouts:
                spans = [range(check.first[p], check.first[p + 1]) for p in open_]
                layouts[key] = (nodes.layout([check.alt_rows[j] for r in spans for j in r]),
                                np.cumsum([0] + [len(r) for r in spans]))
            lay, cuts = layouts[key]
            per_block = nodes.penalties(node, lay, int(cuts[-1]), beta, slack * inv_norms, KEEP)
            pen = per_block.sum(axis=0)
            starts = cuts[:-1]
            least = np.minimum.reduceat(pen, starts)  # per open disjunction
            least_b = np.minimum.reduceat(per_block, starts, axis=1)  # per block too
            node_low = max(least.max(), least_b.max(axis=1).sum() if BLOCKWISE else 0.0)
            if _beyond(node.value + node_low, limit):
                continue  # the open disjunctions cost the incumbent with every alternative
            pick = int(np.argmax(least))  # the dearest disjunction
            branch = open_[pick]
            others = np.delete(np.arange(len(open_)), pick)
            mine = slice(cuts[pick], cuts[pick + 1])
            other = least[others].max() if others.size else 0.0
            low = node.value + np.maximum(pen[mine], other)
            if BLOCKWISE:
                other_b = (least_b[:, others].max(axis=1) if others.size
                           else np.zeros(least_b.shape[0]))
                low = np.maximum(low, node.value + np.maximum(
                    per_block[:, mine], other_b[:, None]).sum(axis=0))
        else:
            _, disj_dist = _distances(check, slack, norms)
            branch = open_[int(np.argmax(disj_dist[open_]))]
            low = np.full(check.first[branch + 1] - check.first[branch], node.value)
        rest = tuple(p for p in pending if p != branch)
        children = []
        alts = range(check.first[branch], check.first[branch + 1])
        for i in (np.argsort(low, kind="stable") if ORDER else range(len(alts))):
            if _beyond(low[i], limit):
                continue
            j = alts[i]
            rows = check.alt_rows[j]
            child_pending = rest + tuple(s for s in check.alt_subs[j] if s not in rest)
            child_mask = mask.copy()
            child_mask[rows] = True
            changed = np.zeros(nodes.n_blocks, dtype=bool)
            changed[nodes.owners(rows[slack[rows] > 0.0])] = True
            block_low = (node.values + per_block[:, cuts[pick] + i]) if penalties else None
            if LAZY:
                children.append((low[i], child_mask, child_pending, None,
                                 (node, changed, block_low)))
                continue
            child = nodes.solve(np.where(child_mask, beta, inf_rows), node, changed,
                                block_low, limit)
            if child is None or child.value >= limit:
                continue
            child.slack = A @ child.u - beta
            ok = check.satisfied_slack(child.slack)
            if all(ok[p] for p in child_pending):
                best, best_u = child.value, child.u
                limit = cut(best)
                continue
            children.append((max(child.value, low[i]), child_mask, child_pending, child, None))
        children.sort(key=lambda c: -c[0])
        stack.extend(children)
    return search_outcome(best, best_u, stack, timed_out, nodes.solves, d)


KEEP = 2
"""Rows bounded per alternative and block (those farthest from the node's optimum): the
drone's alternatives have up to 68 rows, the cone bound of the two farthest is almost that of
all (the same LPs at T = 80) at a fraction of the cost."""

ORDER = True
"""Children by increasing cone bound (measured with children solved at their parent's
expansion: planar N = 4 153 → 141 LPs; N = 3 mixed)."""

LAZY = True
"""Children pushed unsolved with their cone bounds and solved when popped (``False``: solved
at their parent's expansion, pushed with their LP values). Ten calls in a row: planar N = 3
129 → 111 HiGHS runs per call, N = 4 222 → 224, the drone at T = 80 32 → 6 LPs."""

DEAREST_FIRST = True
BLOCKWISE = True
"""Also the block-by-block node and child bounds of the module docstring."""
"""Among a child's blocks to solve, the one with the largest cone penalty first (the likeliest
to reach the incumbent or be infeasible; planar N = 2 66 → 53 HiGHS runs, N = 3 143 → 129)."""


def _beyond(low: float, limit: float) -> bool:
    """Whether the cone bound ``low`` prunes against ``limit`` (with
    :data:`~stmpc.planning.vertex_cone.PRUNE_TOL`)."""
    return low == np.inf or low - PRUNE_TOL * max(1.0, abs(low)) >= limit
