"""A lower bound on the cost of an open-loop interval (DESIGN.md §3.10, "How few samples").

The trigger procedure (DESIGN.md §2) grants ``τ ≥ k`` at a trigger ``(t, x, I)`` only when
the belief is safe at ``t+1 … t+k``: every piece ``(P, J)`` lies in ``𝔛_{t+j}^J``. The belief
is an outer approximation of the states the plant can reach with their true remaining sets
(§3.1), and ``𝔛_s^J ⊆ C_s^J ∩ X`` (the current-instant constraints), with ``𝔛_s^J = ∅`` when a
U' of ``J`` has its deadline ``b < s``. So *every* disturbance sequence ``w ∈ W^k`` must give a
trajectory ``x^w`` with, for ``j = 1..k``:

* ``x^w_{t+j} ∈ X``, and ``x^w_{t+j} ∈ H_i`` for every G ``i`` of ``I`` with ``t+j`` in its window;
* for every U' ``i`` of ``I_1 = update_t(I, x)`` with ``b_i < t + k``: some witness instant
  ``s ∈ [max(a_i, t+1), b_i]`` with ``x^w_s ∈ H¹_i ∩ H²_i`` and ``x^w_{s'} ∈ H¹_i`` for
  ``s' ∈ [max(a_i, t+1), s)``;

and the plan, a solution of Problem 1, has a nominal trajectory ``x̂`` with the same
conditions ``K`` deep. Imposing them only for a finite set of sequences (the nominal one and
the constant sequences at the vertices of ``W``, which span the extremes of the drift) and
dropping the ones whose region is a union (a disjunction inside ``φ``) relaxes the condition,
so the minimum of ``J(u_{t:t+k−1})`` over it is a *lower bound* on the cost of the first ``k``
inputs of any plan that earns ``τ ≥ k``; ``+∞`` (no such input) proves that no plan earns
``τ ≥ k``. The witness instants are disjunctions, one per (sequence, U'); the minimum is found
exactly by a depth-first branch and bound over them, each node a convex QP (DAQP), a node
pruned when its QP is infeasible or not below the best leaf (adding rows never lowers a QP's
optimum). Quadratic input costs only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.geometry import ops
from stmpc.planning.cost_terms import input_hessian
from stmpc.planning.daqp_adapter import INFEASIBLE, RowSwitchedQP
from stmpc.planning.planner import planner_for
from stmpc.problem.cost import QuadraticInputCost


@dataclass(frozen=True, eq=False)
class IntervalBound:
    """The bound of :func:`interval_cost_bound`.

    ``cost``: the least ``J(u_{t:t+k−1})`` of the relaxation (``inf`` when it is infeasible: no
    plan earns ``τ ≥ k``); ``inputs`` ``(k, m)`` its minimiser (``None`` when infeasible);
    ``witness``: for each (sequence, U') decision the witness instant chosen; ``sequences``:
    the disturbance sequences used (one ``w`` repeated, the first the nominal ``w = 0``);
    ``nodes``: the QPs solved.
    """

    cost: float
    inputs: np.ndarray | None
    witness: tuple[tuple[int, int, int], ...]
    sequences: tuple[np.ndarray, ...]
    nodes: int


def _offsets(A: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
    """``d_j = Σ_{i<j} A^i w`` for ``j = 0..k`` (the drift of a constant ``w``), ``(k+1, n)``."""
    out = np.zeros((k + 1, A.shape[0]))
    for j in range(1, k + 1):
        out[j] = A @ out[j - 1] + w
    return out


def _single(region) -> tuple[np.ndarray, np.ndarray] | None:
    """``(H, h)`` of a region with one disjunct (``None`` for a union; ``true`` gives 0 rows)."""
    if len(region.disjuncts) != 1:
        return None
    return region.disjuncts[0].as_halfspaces()


@dataclass(frozen=True, eq=False)
class SequenceTargets:
    """The conditions of the module docstring as rows on the first ``k`` inputs ``(G, g)``
    (``G`` of ``k·m`` columns, ``G u ≤ g``): ``always`` (X and the G sub-tasks, every sequence)
    and one disjunction per (sequence, U') in ``decisions``, ``(s, i, [(instant, G, g), …])``."""

    k: int
    always: tuple[np.ndarray, np.ndarray]
    decisions: tuple[tuple[int, int, tuple[tuple[int, np.ndarray, np.ndarray], ...]], ...]
    sequences: tuple[np.ndarray, ...]

    def choices(self) -> list[list[tuple[np.ndarray, np.ndarray]]]:
        """The targets as ``first_input_choices`` of :func:`stmpc.planning.plan`."""
        out = [[self.always]] if self.always[0].shape[0] else []
        out += [[(G, g) for _, G, g in options] for _, _, options in self.decisions]
        return out


def sequence_targets(scenario, t: int, x: np.ndarray, indices: frozenset[int], k: int,
                     K: float = 0.0, sequences: list[np.ndarray] | None = None,
                     margin: float = 0.0, nominal: bool = True) -> SequenceTargets:
    """The rows of the conditions for ``τ ≥ k`` at the trigger ``(t, x, I)`` (module
    docstring): the nominal trajectory ``K`` deep (left out when not ``nominal``: Problem 1
    states it already), each constant disturbance of ``sequences`` (default: the vertices of
    ``W``) ``margin`` deep."""
    form = scenario.normal_form
    system = scenario.system
    T = form.horizon
    k = int(k)
    if not 1 <= k <= T - t:
        raise ValueError(f"k = {k} is not in 1..{T - t}")
    x = np.asarray(x, dtype=float).reshape(-1)
    m = system.m
    dyn = planner_for(scenario).dynamics(t)
    gamma = dyn.gamma[:, :, :k * m]
    free = dyn.phi @ x
    if sequences is None:
        sequences = [np.asarray(v, dtype=float) for v in ops.vertices(scenario.W)]
    seqs = [np.zeros(system.n)] * bool(nominal) + [np.asarray(w, dtype=float).reshape(-1)
                                                   for w in sequences]
    drift = [_offsets(system.A, w, k) for w in seqs]
    margins = [float(K)] * bool(nominal) + [float(margin)] * len(sequences)

    def rows(H: np.ndarray, h: np.ndarray, j: int, s: int, deep: float):
        """``H x^s_{t+j} ≤ h − deep`` as ``(G, g)`` on ``u``."""
        return H @ gamma[j], h - deep - H @ (free[j] + drift[s][j])

    always = []
    X = scenario.X
    for s in range(len(seqs)):
        for j in range(1, k + 1):
            always.append(rows(X.A, X.b, j, s, 0.0))
    for i in indices:  # G sub-tasks inside their window (the current instant is observed)
        sub = form.subtasks[i]
        keep = _single(form.keep_region(i)) if sub.kind == "G" else None
        if keep is None or keep[0].shape[0] == 0:
            continue
        for j in range(max(1, sub.a - t), min(k, sub.b - t) + 1):
            for s in range(len(seqs)):
                always.append(rows(*keep, j, s, margins[s]))
    # U' sub-tasks whose deadline falls inside the interval: one disjunction per sequence
    decisions = []
    for i in sorted(form.update(indices, x, t)):
        sub = form.subtasks[i]
        if sub.kind != "U" or sub.b > t + k:
            continue
        witness = _single(form.witness_region(i))
        keep = _single(form.keep_region(i))
        if witness is None:
            continue
        first = max(sub.a, t + 1)
        for s in range(len(seqs)):
            options = []
            for at in range(first, sub.b + 1):
                parts = [rows(*witness, at - t, s, margins[s])]
                if keep is not None and keep[0].shape[0]:
                    parts += [rows(*keep, j - t, s, margins[s]) for j in range(first, at)]
                options.append((at, np.vstack([G for G, _ in parts]),
                                np.concatenate([g for _, g in parts])))
            decisions.append((s, i, tuple(options)))
    G0 = np.vstack([G for G, _ in always]) if always else np.zeros((0, k * m))
    g0 = np.concatenate([g for _, g in always]) if always else np.zeros(0)
    return SequenceTargets(k, (G0, g0), tuple(decisions), tuple(seqs))


def interval_cost_bound(scenario, t: int, x: np.ndarray, indices: frozenset[int], k: int,
                        K: float = 0.0, sequences: list[np.ndarray] | None = None
                        ) -> IntervalBound:
    """The lower bound of the module docstring for ``τ ≥ k`` at the trigger ``(t, x, I)``.

    ``K``: Problem 1's margin on the nominal trajectory (``0`` bounds any input sequence, plan
    of Problem 1 or not). ``sequences``: the constant disturbances ``w`` to impose besides the
    nominal one (default: the vertices of ``W``)."""
    cost = scenario.cost
    if not isinstance(cost, QuadraticInputCost):
        raise ValueError("interval_cost_bound handles quadratic input costs only")
    targets = sequence_targets(scenario, t, x, indices, k, K, sequences)
    m = scenario.system.m
    dyn = planner_for(scenario).dynamics(t)
    blocks = [targets.always] + [(G, g) for _, _, opts in targets.decisions for _, G, g in opts]
    A = np.vstack([G for G, _ in blocks])
    b = np.concatenate([g for _, g in blocks])
    n_always = targets.always[0].shape[0]
    decisions, start = [], n_always
    for s, i, options in targets.decisions:
        opts = []
        for at, G, _ in options:
            opts.append((at, np.arange(start, start + G.shape[0])))
            start += G.shape[0]
        decisions.append((s, i, opts))
    H = input_hessian(cost, m, k)
    qp = RowSwitchedQP(H, np.zeros(k * m), A, dyn.u_lower[:k * m], dyn.u_upper[:k * m])
    base = np.full(A.shape[0], np.inf)
    base[:n_always] = b[:n_always]

    value, best_u, chosen, nodes = _depth_first(qp, A, b, base, decisions, {})
    u = None if best_u is None else np.asarray(best_u).reshape(k, m)
    return IntervalBound(float(value), u, chosen, targets.sequences, nodes)


def _depth_first(qp: RowSwitchedQP, A: np.ndarray, b: np.ndarray, base: np.ndarray,
                 decisions: list, preferred: dict[int, int]
                 ) -> tuple[float, np.ndarray | None, tuple, int]:
    """Exact depth-first branch and bound over ``decisions`` (one ``(s, i, options)`` per
    disjunction, ``options`` the ``(at, rows)`` alternatives switching rows of ``A u ≤ b`` on):
    the least node QP value over the choices of one option each, the minimiser, the choices
    ``(s, i, at)`` and the number of QPs. A node is pruned when its QP (a relaxation of every
    completion) is infeasible or no better than the incumbent. Options are tried in the order
    of ``preferred`` (the hinted ``at`` per depth first), then by how nearly the parent's
    minimiser meets them."""
    best: list = [np.inf, None, ()]
    nodes = [0]

    def search(depth: int, upper_rows: np.ndarray, chosen: tuple, warm) -> None:
        nodes[0] += 1
        sol = qp.solve(upper_rows.copy(), warm)
        if sol.status == INFEASIBLE or sol.value >= best[0] - 1e-12:
            return
        if depth == len(decisions):
            best[0], best[1], best[2] = sol.value, sol.u.copy(), chosen
            return
        s, i, options = decisions[depth]
        hinted = preferred.get(depth)
        for at, rows in sorted(options, key=lambda o: (o[0] != hinted,
                                                       -_slack(A, b, o[1], sol.u))):
            child = upper_rows.copy()
            child[rows] = b[rows]
            search(depth + 1, child, chosen + ((s, i, at),), sol.active)

    search(0, base, (), None)
    return best[0], best[1], tuple(best[2]), nodes[0]


def _slack(A: np.ndarray, b: np.ndarray, rows: np.ndarray, u: np.ndarray) -> float:
    """The least slack of ``rows`` at ``u`` (positive: all met)."""
    if rows.size == 0:
        return np.inf
    return float(np.min(b[rows] - A[rows] @ u))


# --------------------------------------------------------------------------- a whole schedule
#: Weight in the schedule bound's QP of the variables without cost (realised disturbances,
#: the plans' continuations; DAQP needs ``H ≻ 0``); the bound subtracts the most it can add.
_FREE_WEIGHT = 1e-8


def schedule_cost_bound(scenario, x0: np.ndarray, indices: frozenset[int],
                        schedule: tuple[int, ...], K: float = 0.0, problem1: bool = True,
                        realised: np.ndarray | None = None,
                        hint: tuple[tuple[int, int, int], ...] = ()) -> IntervalBound:
    """A lower bound on the cost ``J(u_{t_0:T−1})`` of any run whose trigger instants are
    ``schedule = (t_0, t_1, …)`` (``T`` implied after the last), starting at ``(t_0, x0, I)``.

    Each segment ``[t_s, t_{s+1})`` is open loop, so the conditions of the module docstring hold
    on it from the state measured at ``t_s``: ``x0`` propagated with the run's inputs and *some*
    disturbance ``w_{t_0:t_s−1} ∈ W`` (variables of the bound: the most favourable ones). They
    are imposed on the nominal trajectory (``K`` deep) and on the constant sequences at the
    vertices of ``W``. On a segment ``s > 0`` the U' sub-tasks imposed are those whose whole
    window lies in ``(t_s, T]`` (pending at ``t_s`` whatever happened before); on the first,
    those of ``update_t(I, x0)``; the G sub-tasks on every segment.

    ``problem1``: each trigger's plan is a solution of Problem 1 at ``K``, so its nominal
    continuation past the segment (inputs of its own, variables of the bound that cost nothing:
    they are not applied) meets, ``K`` deep, the G sub-tasks and the U' above whose deadline
    falls after the segment. ``False`` bounds any controller whose intervals the trigger
    procedure grants. ``hint``: an earlier bound's ``witness`` (same scenario and schedule),
    whose choices are tried first (only the search order changes). ``realised``: the
    disturbances ``w_{t_0}, w_{t_0+1}, …`` of one run (``(≥ t_last − t_0, n)``) to fix instead
    (the bound of that run's cost). Quadratic input costs only."""
    cost = scenario.cost
    if not isinstance(cost, QuadraticInputCost):
        raise ValueError("schedule_cost_bound handles quadratic input costs only")
    form, system = scenario.normal_form, scenario.system
    T = form.horizon
    t0 = int(schedule[0])
    ends = [int(v) for v in schedule] + [T]
    if any(b <= a for a, b in zip(ends, ends[1:], strict=False)):
        raise ValueError(f"schedule {schedule} must increase strictly, below T = {T}")
    n, m = system.n, system.m
    N = T - t0
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    dyn = planner_for(scenario).dynamics(t0)
    # variables: u (N·m), realised w before the last trigger, one continuation per segment
    nu, nw = N * m, (ends[-2] - t0) * n
    fixed = np.zeros(nw)
    if realised is not None:  # no disturbance variables: their values enter the constants
        fixed = np.asarray(realised, dtype=float).reshape(-1, n)[:nw // n].reshape(-1)
        nw_all, nw = nw, 0
    else:
        nw_all = nw
    cont_at: list[int | None] = []
    nz = nu + nw
    for seg in range(len(ends) - 1):
        if problem1 and ends[seg + 1] < T:
            cont_at.append(nz)
            nz += (T - ends[seg + 1]) * m
        else:
            cont_at.append(None)
    omega = np.zeros((N + 1, n, nw_all))  # x_{t0+j} gets Ω_j w
    for j in range(1, N + 1):
        omega[j] = system.A @ omega[j - 1]
        if (j - 1) * n < nw_all:
            omega[j][:, (j - 1) * n:j * n] += np.eye(n)
    vertices = [np.asarray(v, dtype=float) for v in ops.vertices(scenario.W)]
    seqs = [np.zeros(n)] + vertices
    margins = [float(K)] + [0.0] * len(vertices)

    def state_map(seg: int, J: int, drift: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``x_{t0+J} = M z + c`` along segment ``seg``'s plan (its continuation after the
        segment), disturbances realised before ``t_seg``, ``drift`` after."""
        M = np.zeros((n, nz))
        M[:, :nu] = dyn.gamma[J]
        realised_part = omega[J].copy()
        realised_part[:, (ends[seg] - t0) * n:] = 0.0
        if nw:
            M[:, nu:nu + nw] = realised_part
        else:
            drift = drift + realised_part @ fixed
        cut = (ends[seg + 1] - t0) * m
        if cont_at[seg] is not None and cut < J * m:
            moved = M[:, cut:nu].copy()
            M[:, cut:nu] = 0.0
            M[:, cont_at[seg]:cont_at[seg] + nu - cut] = moved
        return M, dyn.phi[J] @ x0 + drift

    rows_A: list[np.ndarray] = []
    rows_b: list[np.ndarray] = []

    def add(H, h, seg: int, J: int, drift: np.ndarray, deep: float) -> np.ndarray:
        M, c = state_map(seg, J, drift)
        start = sum(r.shape[0] for r in rows_A)
        rows_A.append(H @ M)
        rows_b.append(h - deep - H @ c)
        return np.arange(start, start + H.shape[0])

    always: list[np.ndarray] = []
    decisions: list[tuple[int, int, list[tuple[int, np.ndarray]]]] = []
    X = scenario.X
    first_pending = form.update(indices, x0, t0)
    for seg, (ts, te) in enumerate(zip(ends, ends[1:], strict=False)):
        stop = T if cont_at[seg] is not None else te  # the nominal runs to T under Problem 1
        drifts = [_offsets(system.A, w, T - ts) for w in seqs]
        for s in range(len(seqs)):
            for t in range(ts + 1, (stop if s == 0 else te) + 1):
                always.append(add(X.A, X.b, seg, t - t0, drifts[s][t - ts], 0.0))
        for i, sub in enumerate(form.subtasks):
            if sub.kind != "G" or (seg == 0 and i not in indices):
                continue
            keep = _single(form.keep_region(i))
            if keep is None or keep[0].shape[0] == 0:
                continue
            for s in range(len(seqs)):
                for t in range(max(ts + 1, sub.a), min(stop if s == 0 else te, sub.b) + 1):
                    always.append(add(*keep, seg, t - t0, drifts[s][t - ts], margins[s]))
        for i, sub in enumerate(form.subtasks):
            if sub.kind != "U" or sub.b <= ts:
                continue
            if (seg == 0 and i not in first_pending) or (seg > 0 and sub.a <= ts):
                continue
            witness, keep = _single(form.witness_region(i)), _single(form.keep_region(i))
            if witness is None:
                continue
            first = max(sub.a, ts + 1)
            for s in range(len(seqs)):
                if sub.b > (stop if s == 0 else te):
                    continue
                options = []
                for at in range(first, sub.b + 1):
                    parts = [add(*witness, seg, at - t0, drifts[s][at - ts], margins[s])]
                    if keep is not None and keep[0].shape[0]:
                        parts += [add(*keep, seg, j - t0, drifts[s][j - ts], margins[s])
                                  for j in range(first, at)]
                    options.append((at, np.concatenate(parts)))
                decisions.append((s, i, options))
    W = scenario.W
    for r in range(nw // n):  # W's own rows for every realised disturbance
        G = np.zeros((W.A.shape[0], nz))
        G[:, nu + r * n:nu + (r + 1) * n] = W.A
        always.append(np.arange(sum(a.shape[0] for a in rows_A),
                                sum(a.shape[0] for a in rows_A) + W.A.shape[0]))
        rows_A.append(G)
        rows_b.append(W.b)
    A = np.vstack(rows_A)
    b = np.concatenate(rows_b)
    H = _FREE_WEIGHT * np.eye(nz)
    H[:nu, :nu] = input_hessian(cost, m, N)
    w_lo, w_hi = ops.bounding_box(W)
    n_cont = nz - nu - nw
    lower = np.concatenate([dyn.u_lower, np.tile(w_lo, nw // n),
                            np.tile(dyn.u_lower[:m], n_cont // m)])
    upper = np.concatenate([dyn.u_upper, np.tile(w_hi, nw // n),
                            np.tile(dyn.u_upper[:m], n_cont // m)])
    qp = RowSwitchedQP(H, np.zeros(nz), A, lower, upper)
    base = np.full(A.shape[0], np.inf)
    on = np.concatenate(always)
    base[on] = b[on]
    free_max = 0.5 * _FREE_WEIGHT * float(
        np.sum(np.maximum(lower[nu:] ** 2, upper[nu:] ** 2)))
    preferred = {depth: at for depth, (_, _, at) in enumerate(hint)}
    value, best_u, chosen, nodes = _depth_first(qp, A, b, base, decisions, preferred)
    if best_u is None:
        return IntervalBound(np.inf, None, (), tuple(seqs), nodes)
    u = np.asarray(best_u)[:nu].reshape(N, m)
    return IntervalBound(max(0.0, float(value) - free_max), u, chosen, tuple(seqs), nodes)
