"""Exact branch and bound over the disjunctions of Problem 1, one convex QP per node.

The disjunctions of a :class:`~stmpc.planning.instance.Problem1Instance` are the witness
instant of every U', the disjuncts of ∨/¬ inside state formulae and the first-input choices
(DESIGN.md §2, §3.6). A node commits one alternative of some of them; its relaxation is the QP

    min ½ uᵀHu  s.t.  u ∈ box(U),  A[r]·u ≤ β[r] for every committed row r,

which drops the undecided disjunctions and so bounds every completion from below. At a node
whose optimum ``u*`` already satisfies every pending disjunction (to ``SAT_TOL``), ``u*`` is
optimal for the whole subtree: it becomes the incumbent. A node is pruned when its bound is
``≥ incumbent·(1 − gap)``. The result is the global optimum to the QP tolerance (``gap = 0``
up to ``1e-9`` relative by default).

Bounds without QPs (DESIGN.md §2; ``docs/DESIGN.md``, planner). ``J = ½ uᵀHu`` is strongly
convex and ``u*`` minimises it over the node's feasible set ``F``, so every ``u ∈ F`` has
``J(u) ≥ J(u*) + ½ ‖u − u*‖²_H``. The ``H``-distance from ``u*`` to the half-space
``a·u ≤ b`` is ``(a·u* − b)₊ / √(a H⁻¹ aᵀ)`` (:func:`row_metric`); to an alternative it is
at least the largest such row distance, to a disjunction at least the smallest over its
alternatives. Hence

* node bound ``J(u*) + ½ max_D dist(u*, D)²`` over the open disjunctions ``D``;
* child bound (alternative ``j`` of the branched ``D``) ``J(u*) + ½ max(dist(u*, j),
  dist(u*, D'))²`` with ``D'`` the farthest other open disjunction.

The search branches on the open disjunction farthest from ``u*`` (the analogue of the most
fractional variable), pushes the children unsolved with their child bounds, cheapest popped
first (depth first), and solves a child only when it is popped and its bound still beats the
incumbent, warm-started from its parent's DAQP working set (a child only adds rows, so that
working set stays valid). An optional ``guess`` (the previous plan shifted) seeds the
incumbent by one QP (:func:`_seed`).

Measured (``scripts/bench.py --section planner``, against the search before: first open
disjunction, every child QP solved at once from an empty working set): planar N = 6 5,661 →
1,161 QPs, N = 8 36,905 → 4,394, the drone at T = 160 453 → 215, at T = 20 16 → 11. Tried and
dropped: probing every alternative at the root (one QP each, as bounds for all nodes: more
QPs than it saves: 80 % of the planar family's infeasible nodes are infeasible only in
combination), and learning conflicting pairs of alternatives from DAQP's multipliers at
infeasible nodes (verified by one QP each: the multipliers name 3–6 alternatives, rarely a
pair, and a learnt pair was never met again).

Node QPs that separate into independent blocks are solved block by block
(:mod:`stmpc.planning.decomposed`), and every child QP gets the incumbent as DAQP's objective
bound (``fval_bound``: its dual objective bounds the node's optimum from below and grows at
every iteration, so a child above the incumbent stops early; DESIGN.md §4.1).

The same search with LP nodes (``max ρ`` over ``(u, ρ)``) gives the largest feasible margin
exactly (:func:`maximise_margin_bnb`, DESIGN.md §3.3).

Notes: a big-M MIQP handed to DAQP's own binary constraints (sense 16, the binaries'
Hessian ``ε·I`` offset by ``−ε/2`` so integer points keep their cost) was measured as the
alternative. On the drone at ``t = 0`` it took 0.20 ms against 0.33 ms here when its
matrices are cached per tree, 0.31 ms when built per call; along disturbed closed-loop runs
(95 solves, matrices built per call, since first-input choices change at every call) 0.21 ms
against 0.20 ms without first-input choices and 0.58 ms against 0.55 ms with six. Equal
speed where it matters, so this search is kept: it needs no big-M constants, returns its
incumbent at a time limit and shares its code with the exact max-margin search.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, replace

import numpy as np

from stmpc.planning.daqp_adapter import RowSwitchedQP
from stmpc.planning.decomposed import BlockQP, node_qp
from stmpc.planning.instance import Problem1Instance, Tree

_clock = time.perf_counter  # module attribute, so that tests can drive the clock

SAT_TOL = 1e-9
"""A row counts as satisfied by a relaxed optimum when ``A[r]·u − β[r] ≤ SAT_TOL``."""


@dataclass(frozen=True)
class BnbOutcome:
    """What the search found: ``status`` "optimal", "infeasible", "time_limit" (incumbent
    kept) or "no_solution" (time limit, no incumbent); ``u`` ``(N·m,)`` (zeros when none),
    ``value`` ``½ uᵀHu``, ``nodes`` QPs solved, ``gap`` relative gap at the end."""

    status: str
    u: np.ndarray
    value: float
    nodes: int
    gap: float


class _Checker:
    """Vectorised test of every disjunction of a tree at a point ``u`` (see :meth:`satisfied`)."""

    def __init__(self, tree: Tree, A: np.ndarray, beta: np.ndarray):
        self.A = A
        self.beta = beta
        dummy = A.shape[0]
        cat, starts, first = [], [], [0]
        self.alt_rows: list[np.ndarray] = []
        self.alt_subs: list[tuple[int, ...]] = []
        nested: list[tuple[int, list[int]]] = []
        pos = 0
        for d, alts in enumerate(tree.alternatives):
            with_subs = []
            for rows, subs in alts:
                j = len(self.alt_rows)
                self.alt_rows.append(rows)
                self.alt_subs.append(subs)
                starts.append(pos)
                cat.append(rows)
                cat.append(np.array([dummy]))
                pos += rows.shape[0] + 1
                if subs:
                    with_subs.append(j)
            first.append(len(self.alt_rows))
            if with_subs:
                nested.append((d, with_subs))
        self.cat = np.concatenate(cat) if cat else np.zeros(0, dtype=np.int64)
        self.starts = np.array(starts, dtype=np.int64)
        self.first = np.array(first, dtype=np.int64)
        self.nested = nested
        self.n_disj = len(tree.alternatives)

    def satisfied(self, u: np.ndarray) -> np.ndarray:
        """Whether each disjunction holds at ``u`` (rows to ``SAT_TOL``), shape ``(D,)``."""
        return self.satisfied_slack(self.A @ u - self.beta)

    def satisfied_slack(self, slack: np.ndarray) -> np.ndarray:
        """:meth:`satisfied` from the row slacks ``A u − β`` ``(R,)``."""
        if not self.n_disj:
            return np.zeros(0, dtype=bool)
        slack = np.append(slack, -np.inf)
        alt_viol = np.maximum.reduceat(slack[self.cat], self.starts)
        alt_ok = alt_viol <= SAT_TOL
        disj_ok = np.logical_or.reduceat(alt_ok, self.first[:-1])
        for d, alts in self.nested:  # increasing d: sub-disjunctions are already final
            for j in alts:
                alt_ok[j] = alt_ok[j] and all(disj_ok[s] for s in self.alt_subs[j])
            disj_ok[d] = alt_ok[self.first[d]:self.first[d + 1]].any()
        return disj_ok


def solve_bnb(inst: Problem1Instance, H: np.ndarray, *, gap: float = 1e-9,
              deadline: float = float("inf"), guess: np.ndarray | None = None,
              f: np.ndarray | None = None, c: float = 0.0) -> BnbOutcome:
    """Minimise ``½ uᵀHu + fᵀu + c`` over Problem 1 (``H`` ``(N·m, N·m)`` positive
    definite; ``f`` ``(N·m,)``, default 0: a state cost's linear term,
    :mod:`stmpc.planning.cost_terms`).

    ``deadline`` is a :func:`time.perf_counter` value after which the search stops; the
    outcome's ``value`` is ``½ uᵀHu + fᵀu + c``. The bounds of the module docstring hold
    with the linear term too (the first-order condition at ``u*`` gives the same
    inequality). ``guess`` (``(N·m,)``, e.g. the previous plan shifted) seeds the incumbent:
    the alternative of every disjunction closest to it is committed and that one QP solved
    (see :func:`_seed`); the answer is exact with or without it.
    """
    d = inst.n_vars
    H = np.asarray(H, dtype=float)
    qp, metric = _workspace(inst, H)
    qp.set_linear(np.zeros(d) if f is None else f)
    solver = qp if c == 0.0 else _Offset(qp, float(c))
    return _search(solver, inst, inst.A, inst.beta, d, gap, deadline, metric, guess)


class _Offset:
    """A QP workspace whose answers' values have the constant ``c`` added (so that the
    search's relative gap is on ``J`` itself)."""

    def __init__(self, qp: RowSwitchedQP, c: float):
        self._qp = qp
        self._c = c

    @property
    def solves(self) -> int:
        return self._qp.solves

    def solve(self, row_upper: np.ndarray, warm=None, bound: float = np.inf):
        sol = self._qp.solve(row_upper, warm, bound - self._c)
        return replace(sol, value=sol.value + self._c) if sol.status == 1 else sol


_WORKSPACES: dict[int, tuple] = {}  # id(A) -> (weakref to A, entry); dropped with A


def cached(store: dict[int, tuple], key: np.ndarray) -> object | None:
    """The entry :func:`remember` stored for the array ``key`` (``None`` if none)."""
    item = store.get(id(key))
    return item[1] if item is not None and item[0]() is key else None


def remember(store: dict[int, tuple], key: np.ndarray, entry: object) -> None:
    """Store ``entry`` for the array ``key`` until ``key`` is garbage-collected."""
    if id(key) not in store:
        weakref.finalize(key, store.pop, id(key), None)
    store[id(key)] = (weakref.ref(key), entry)


def _workspace(inst: Problem1Instance, H: np.ndarray
               ) -> tuple[RowSwitchedQP | BlockQP, np.ndarray]:
    """The DAQP workspace (one per independent block, :mod:`stmpc.planning.decomposed`) and
    the row metric of ``(inst.A, H, box)``, kept while ``inst.A`` lives (the planner's cached
    rows at ``(t, I)``): on the drone at T = 160 the setup alone takes ~11 ms, a fifth of the
    search."""
    entry = cached(_WORKSPACES, inst.A)
    if entry is not None:
        H0, lo, hi, qp, metric = entry
        if (H0.shape == H.shape and np.array_equal(H0, H) and np.array_equal(lo, inst.u_lower)
                and np.array_equal(hi, inst.u_upper)):
            qp.solves = 0
            return qp, metric
    qp = node_qp(H, inst.A, inst.u_lower, inst.u_upper)
    metric = row_metric(H, inst.A, inst.m)
    remember(_WORKSPACES, inst.A, (H.copy(), inst.u_lower.copy(), inst.u_upper.copy(), qp, metric))
    return qp, metric


def row_metric(H: np.ndarray, A: np.ndarray, m: int) -> np.ndarray:
    """``√(a_r H⁻¹ a_rᵀ)`` per row: the ``H``-distance from ``u`` to ``{a_r·u ≤ b}`` is
    ``(a_r·u − b)₊ / √(a_r H⁻¹ a_rᵀ)``. ``H`` block diagonal with ``(m, m)`` blocks (the
    planner's ``2·blockdiag(R)``) is inverted block by block, otherwise densely."""
    d = H.shape[0]
    if d == 0:
        return np.zeros(A.shape[0])
    N = d // m
    blocks = H.reshape(N, m, N, m)
    diag = blocks[np.arange(N), :, np.arange(N), :]  # (N, m, m)
    if N * m == d and np.count_nonzero(H) == np.count_nonzero(diag):
        inv = np.linalg.inv(diag)
        Ab = A.reshape(A.shape[0], N, m)
        sq = np.einsum("rki,kij,rkj->r", Ab, inv, Ab)
    else:
        sq = np.einsum("rd,rd->r", A, np.linalg.solve(H, A.T).T)
    return np.sqrt(np.maximum(sq, 0.0))


def maximise_margin_bnb(inst: Problem1Instance, *, gap: float = 1e-9,
                        deadline: float = float("inf")) -> BnbOutcome:
    """The largest margin ``ρ`` for which Problem 1 is feasible (``inst.margin`` is ``None``).

    Same search over ``(u, ρ)`` with the rows ``A[r]·u + shift[r]·ρ ≤ β⁰[r]``, every node an
    LP ``max ρ`` (DAQP), ``ρ`` within :meth:`Problem1Instance.margin_bounds`. The outcome's
    ``value`` is ``ρ*`` and ``u`` has the inputs only.
    """
    if inst.margin is not None:
        raise ValueError("maximising the margin needs an instance with a variable margin")
    lo, hi = inst.margin_bounds()
    d = inst.n_vars
    A = np.hstack([inst.A, inst.shift[:, None]])
    f = np.zeros(d + 1)
    f[-1] = -1.0
    lp = RowSwitchedQP(None, f, A, np.append(inst.u_lower, lo), np.append(inst.u_upper, hi))
    out = _search(lp, inst, A, inst.beta0, d + 1, gap, deadline, None, None)
    return BnbOutcome(out.status, out.u[:d], -out.value, out.nodes, out.gap)


def _distances(check: _Checker, slack: np.ndarray, metric: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(alt, disj)``: lower bounds on the ``H``-distance from ``u`` (row slacks ``slack``)
    to each alternative's rows (the largest single-row distance) and to each disjunction (the
    smallest over its alternatives); sub-disjunctions are ignored, which keeps them bounds."""
    with np.errstate(divide="ignore", invalid="ignore"):
        row = np.where(slack > SAT_TOL, slack / metric, 0.0)
    row = np.append(np.nan_to_num(row, nan=np.inf, posinf=np.inf), 0.0)
    alt = np.maximum.reduceat(row[check.cat], check.starts)
    disj = np.minimum.reduceat(alt, check.first[:-1])
    return alt, disj


def _search(solver: RowSwitchedQP | BlockQP, inst: Problem1Instance, A: np.ndarray,
            beta: np.ndarray, d: int, gap: float, deadline: float, metric: np.ndarray | None,
            guess: np.ndarray | None, bounds: bool = True) -> BnbOutcome:
    """Depth-first branch and bound of the module docstring over rows ``A z ≤ beta``.

    With ``metric`` and ``bounds`` (QP nodes, ``H`` positive definite) children are pushed
    unsolved with the bound ``v + ½ dist²`` of the module docstring and solved when popped,
    warm-started from their parent's working set; otherwise (LP nodes) every child is solved
    at once, and ``metric`` (if any) only chooses the disjunction to branch on.
    """
    lazy = metric is not None and bounds
    check = _Checker(inst.tree, A, beta)
    n_rows = A.shape[0]
    inf_rows = np.full(n_rows, np.inf)

    def relax(mask: np.ndarray, warm=None, bound: float = np.inf):
        if bound < np.inf and BOUNDED:  # QP nodes: DAQP stops once its dual bound passes it
            return solver.solve(np.where(mask, beta, inf_rows), warm, bound)
        return solver.solve(np.where(mask, beta, inf_rows), warm)

    def cut(best: float) -> float:
        return best - gap * abs(best) if best < np.inf else np.inf

    mask0 = np.zeros(n_rows, dtype=bool)
    mask0[inst.base_rows] = True
    root = relax(mask0)
    if root.status != 1:
        return BnbOutcome("infeasible", np.zeros(d), float("nan"), solver.solves, float("nan"))
    best_u, best = None, np.inf
    if guess is not None and lazy and check.n_disj:
        seeded = _seed(check, inst.tree, mask0, guess, metric, relax, root.active)
        if seeded is not None:
            best, best_u = seeded.value, seeded.u
    limit = cut(best)  # prune at or above this value (updated with the incumbent)
    # stack entries: (bound, mask, pending disjunctions, solution or None, parent's working set)
    stack = [(root.value, mask0, tuple(inst.tree.root), root, None)]
    timed_out = False
    while stack:
        if _clock() > deadline:
            timed_out = True
            break
        bound, mask, pending, sol, warm = stack.pop()
        if bound >= limit:
            continue
        if sol is None:
            sol = relax(mask, warm, limit if lazy else np.inf)
            if sol.status != 1 or sol.value >= limit:
                continue
        z, value = sol.u, sol.value
        slack = A @ z - beta
        disj_ok = check.satisfied_slack(slack)
        open_ = [p for p in pending if not disj_ok[p]]
        if not open_:
            if value < best:
                best, best_u = value, z
                limit = cut(best)
            continue
        if metric is not None:
            alt_dist, disj_dist = _distances(check, slack, metric)
            far = disj_dist[open_]
            order = np.argsort(-far, kind="stable")
            if lazy and value + 0.5 * far[order[0]] ** 2 >= limit:
                continue
            branch = open_[int(order[0])]
            other = far[order[1]] if len(open_) > 1 else 0.0
        else:
            branch = open_[0]
        rest = tuple(p for p in pending if p != branch)
        children = []
        for j in range(check.first[branch], check.first[branch + 1]):
            child_pending = rest + tuple(s for s in check.alt_subs[j] if s not in rest)
            child_mask = mask.copy()
            child_mask[check.alt_rows[j]] = True
            if lazy:
                child_bound = value + 0.5 * max(alt_dist[j], other) ** 2
                if child_bound < limit:
                    children.append((child_bound, child_mask, child_pending, None, sol.active))
                continue
            child = relax(child_mask)
            if child.status != 1 or child.value >= limit:
                continue
            ok = check.satisfied(child.u)
            if all(ok[p] for p in child_pending):
                best, best_u = child.value, child.u
                limit = cut(best)
                continue
            children.append((child.value, child_mask, child_pending, child, None))
        children.sort(key=lambda c: -c[0])
        stack.extend(children)
    return search_outcome(best, best_u, stack, timed_out, solver.solves, d)


def search_outcome(best: float, best_u: np.ndarray | None, stack: list, timed_out: bool,
                   solves: int, d: int) -> BnbOutcome:
    """The outcome of a depth-first search that ended with incumbent ``(best, best_u)`` and the
    unexplored ``stack`` (entries ``(bound, ...)``): "optimal", "infeasible", or at a time
    limit "time_limit" with the relative gap to the lowest open bound ("no_solution" without
    an incumbent). ``d``: the number of inputs."""
    if best_u is None:
        status = "no_solution" if timed_out else "infeasible"
        return BnbOutcome(status, np.zeros(d), float("nan"), solves, float("nan"))
    if timed_out:
        low = min([best] + [entry[0] for entry in stack])
        rel = (best - low) / max(abs(best), 1e-12)
        return BnbOutcome("time_limit", best_u, best, solves, rel)
    return BnbOutcome("optimal", best_u, best, solves, 0.0)


BOUNDED = True


def _seed(check: _Checker, tree: Tree, mask0: np.ndarray, guess: np.ndarray,
          metric: np.ndarray, relax, warm) -> object | None:
    """The QP with, for every disjunction reached from the root, the alternative closest to
    ``guess`` (in the distance of :func:`_distances`) committed; its solution when feasible.

    Every disjunction that must hold then holds through a committed alternative, so a
    feasible answer is a feasible point of Problem 1: an incumbent."""
    guess = np.asarray(guess, dtype=float).reshape(-1)
    if guess.shape[0] != check.A.shape[1]:
        return None
    alt_dist, _ = _distances(check, check.A @ guess - check.beta, metric)
    mask = mask0.copy()
    todo, seen = list(tree.root), set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        lo, hi = check.first[p], check.first[p + 1]
        j = lo + int(np.argmin(alt_dist[lo:hi]))
        mask[check.alt_rows[j]] = True
        todo.extend(check.alt_subs[j])
    sol = relax(mask, None)
    return sol if sol.status == 1 else None
