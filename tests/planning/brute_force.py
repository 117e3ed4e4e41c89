"""Test-only oracle for Problem 1: enumerate every combination of choices, one convex
program per combination, solved with HiGHS (not the planner's DAQP or SCIP).

Nothing here uses :mod:`stmpc.planning` (except the cost classes, which are data): the DNF
of a state formula is recomputed from the syntax tree, the remaining formula is unrolled from
the normal form's sub-tasks, and the states are rolled out with ``LinearSystem.simulate``.
A combination fixes the witness instant of every U', the disjunct of every state formula at
every instant it is needed, and the alternative of every first-input disjunction.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from stmpc.problem.cost import L1InputCost, QuadraticInputCost
from stmpc.problem.scenario import Scenario
from stmpc.spec.ast import And, Not, Or, Predicate, TrueFormula

CONST_TOL = 1e-9

Row = tuple[int, np.ndarray, float]  # (instant s, a, b): a·x_s − b ≥ margin


def dnf(formula, negate: bool = False) -> list[list[tuple[np.ndarray, float]]]:
    """Disjuncts of ``formula`` (each a list of ``(a, b)`` meaning ``a·x − b ≥ 0``)."""
    if isinstance(formula, TrueFormula):
        return [] if negate else [[]]
    if isinstance(formula, Predicate):
        a, b = np.array(formula.coeffs, dtype=float), float(formula.bound)
        return [[(-a, -b)]] if negate else [[(a, b)]]
    if isinstance(formula, Not):
        return dnf(formula.child, not negate)
    parts = [dnf(child, negate) for child in formula.children]
    conjunctive = isinstance(formula, And) != negate
    assert isinstance(formula, (And, Or))
    if not conjunctive:
        return [d for part in parts for d in part]
    return [[row for d in combo for row in d] for combo in itertools.product(*parts)]


def requirement_groups(scenario: Scenario, t: int, indices: frozenset[int]
                       ) -> list[list[list[Row]]]:
    """Groups of options (each a list of rows); one option per group must hold."""
    form = scenario.normal_form
    groups: list[list[list[Row]]] = []
    for i in sorted(indices):
        sub = form.subtasks[i]
        start, end = max(sub.a, t), sub.b
        if end < t:
            continue
        keep = dnf(sub.keep)
        if sub.kind == "G":
            for s in range(start, end + 1):
                groups.append([[(s, a, b) for a, b in d] for d in keep])
            continue
        reach = dnf(sub.reach)
        options = []
        for w in range(start, end + 1):
            per_instant = [[[(s, a, b) for a, b in d] for d in keep] for s in range(start, w + 1)]
            per_instant.append([[(w, a, b) for a, b in d] for d in reach])
            for combo in itertools.product(*per_instant):
                options.append([row for part in combo for row in part])
        groups.append(options)
    return groups


def n_combinations(scenario: Scenario, t: int, indices: frozenset[int]) -> int:
    """How many combinations :func:`brute_force` would enumerate."""
    return int(np.prod([len(g) for g in requirement_groups(scenario, t, indices)]))


@dataclass(frozen=True)
class Oracle:
    """``cost`` (``inf`` if infeasible), ``inputs`` ``(N, m)`` or ``None``, ``max_margin``
    (the largest margin with margin 0 at ``t``; ``-inf`` when no combination is possible)."""

    cost: float
    inputs: np.ndarray | None
    max_margin: float


def draw_instance(rng: np.random.Generator, make_scenario, max_combinations: int,
                  feasible: bool = True):
    """``(scenario, t, I, K, oracle)``: scenarios from ``make_scenario(rng)`` with a random
    ``t ∈ {0, 1}``, the sub-tasks pending at ``t`` and ``K ∈ {0, 0.05, 0.2}``, redrawn while the
    brute force would try more than ``max_combinations`` witness choices (or, with
    ``feasible``, while it finds no solution); ``oracle`` is the brute force's answer."""
    while True:
        sc = make_scenario(rng)
        t = int(rng.integers(0, 2))
        form = sc.normal_form
        indices = form.all_indices - form.before(t)
        K = float(rng.choice([0.0, 0.05, 0.2]))
        if n_combinations(sc, t, indices) > max_combinations:
            continue
        oracle = brute_force(sc, t, sc.x0, indices, K, with_margin=False)
        if np.isfinite(oracle.cost) or not feasible:
            return sc, t, indices, K, oracle


def _affine_rollout(scenario: Scenario, x: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray]:
    """``x_{t+k} = x0[k] + M[k] u`` (k = 0..N) via ``simulate`` on basis inputs."""
    sys = scenario.system
    m = sys.m
    x0 = sys.simulate(x, np.zeros((N, m)))
    M = np.zeros((N + 1, sys.n, N * m))
    for j in range(N * m):
        e = np.zeros(N * m)
        e[j] = 1.0
        M[:, :, j] = sys.simulate(np.zeros(sys.n), e.reshape(N, m))
    return x0, M


def _solve_highs(n_var: int, cost_vec: np.ndarray, hessian: np.ndarray | None,
                 G: np.ndarray, h: np.ndarray, lower: np.ndarray, upper: np.ndarray
                 ) -> tuple[float, np.ndarray | None]:
    """``min cᵀz + ½ zᵀQz`` s.t. ``G z ≤ h``, ``lower ≤ z ≤ upper`` with HiGHS."""
    import highspy

    hs = highspy.Highs()
    hs.setOptionValue("output_flag", False)
    hs.setOptionValue("primal_feasibility_tolerance", 1e-10)
    hs.setOptionValue("dual_feasibility_tolerance", 1e-10)
    lp = highspy.HighsLp()
    lp.num_col_ = n_var
    lp.num_row_ = G.shape[0]
    lp.col_cost_ = np.asarray(cost_vec, dtype=float)
    lp.col_lower_ = np.asarray(lower, dtype=float)
    lp.col_upper_ = np.asarray(upper, dtype=float)
    lp.row_lower_ = np.full(G.shape[0], -highspy.kHighsInf)
    lp.row_upper_ = np.asarray(h, dtype=float)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    nz = [np.flatnonzero(row) for row in G]
    lp.a_matrix_.start_ = np.concatenate([[0], np.cumsum([len(z) for z in nz])]).astype(np.int32)
    lp.a_matrix_.index_ = np.concatenate(nz + [np.zeros(0, dtype=int)]).astype(np.int32)
    lp.a_matrix_.value_ = np.concatenate([row[z] for row, z in zip(G, nz, strict=True)]
                                         + [np.zeros(0)])
    model = highspy.HighsModel()
    model.lp_ = lp
    if hessian is not None:
        tri = np.tril(hessian)
        hes = highspy.HighsHessian()
        hes.dim_ = n_var
        hes.format_ = highspy.HessianFormat.kTriangular
        cols = [np.flatnonzero(tri[:, j]) for j in range(n_var)]
        hes.start_ = np.concatenate([[0], np.cumsum([len(c) for c in cols])]).astype(np.int32)
        hes.index_ = np.concatenate(cols).astype(np.int32)
        hes.value_ = np.concatenate([tri[c, j] for j, c in enumerate(cols)])
        model.hessian_ = hes
    hs.passModel(model)
    hs.run()
    status = hs.modelStatusToString(hs.getModelStatus())
    if status != "Optimal":
        assert status in ("Infeasible", "Primal infeasible or unbounded"), status
        return np.inf, None
    return float(hs.getInfo().objective_function_value), np.array(hs.getSolution().col_value)


def brute_force(scenario: Scenario, t: int, x: np.ndarray, indices: frozenset[int], K: float,
                first_input_choices=(), with_margin: bool = True) -> Oracle:
    """The optimum of Problem 1 by enumeration (and the max margin when ``with_margin``)."""
    sys = scenario.system
    T = scenario.horizon
    N, m = T - t, sys.m
    x = np.asarray(x, dtype=float)
    x0, M = _affine_rollout(scenario, x, N)
    d = N * m
    # hard rows: X for k = 1..N, U for every input
    hard_G = [scenario.X.A @ M[k] for k in range(1, N + 1)]
    hard_h = [scenario.X.b - scenario.X.A @ x0[k] for k in range(1, N + 1)]
    for k in range(N):
        block = np.zeros((scenario.U.A.shape[0], d))
        block[:, k * m:(k + 1) * m] = scenario.U.A
        hard_G.append(block)
        hard_h.append(scenario.U.b)
    hard_G = np.vstack(hard_G) if hard_G else np.zeros((0, d))
    hard_h = np.concatenate(hard_h) if hard_h else np.zeros(0)
    groups = requirement_groups(scenario, t, indices)
    for disjunction in first_input_choices:
        groups.append([[("u", np.asarray(G, float), np.asarray(g, float))]
                       for G, g in disjunction])
    cost = scenario.cost
    best, best_u, best_margin = np.inf, None, -np.inf
    for combo in itertools.product(*groups):
        rows = [row for option in combo for row in option]
        G_rows, h_rows, shift, ok = [], [], [], True
        for row in rows:
            if row[0] == "u":
                _, Gu, gu = row
                block = np.zeros((Gu.shape[0], d))
                block[:, :m] = Gu
                G_rows.append(block)
                h_rows.append(gu)
                shift.append(np.zeros(Gu.shape[0]))
                continue
            s, a, b = row
            k = s - t
            if k == 0:
                if a @ x - b < -CONST_TOL:
                    ok = False
                    break
                continue
            G_rows.append((-a @ M[k])[None, :])
            h_rows.append(np.array([a @ x0[k] - b]))
            shift.append(np.ones(1))
        if not ok:
            continue
        G = np.vstack([hard_G] + G_rows) if G_rows else hard_G
        h0 = np.concatenate([hard_h] + h_rows) if h_rows else hard_h
        sh = np.concatenate([np.zeros(hard_h.shape[0])] + shift) if shift else \
            np.zeros(hard_h.shape[0])
        if d == 0:
            feasible = bool(np.all(h0 - K * sh >= -CONST_TOL))
            if feasible and 0.0 < best:
                best, best_u = 0.0, np.zeros(0)
            continue
        value, z = _program(cost, G, h0 - K * sh, d, m, N, x0, M, t)
        if value < best:
            best, best_u = value, z[:d]
        if with_margin:
            best_margin = max(best_margin, _max_margin(G, h0, sh, d))
    inputs = None if best_u is None else best_u.reshape(N, m)
    return Oracle(best, inputs, best_margin)


def _state_terms(cost, x0: np.ndarray, M: np.ndarray, t: int, N: int
                 ) -> tuple[np.ndarray, np.ndarray, float]:
    """``(H, c, offset)`` of the state terms ``Σ_{k=1..N} (x_k − r)ᵀW_k(x_k − r)`` over the
    rollout ``x_k = x0[k] + M[k] u`` (``W_N`` with the terminal weight), written out from the
    cost's own fields: ``½ uᵀHu + cᵀu + offset``."""
    n, d = x0.shape[1], M.shape[2]
    Q = np.zeros((n, n)) if cost.Q is None else np.asarray(cost.Q, dtype=float)
    P = np.zeros((n, n)) if cost.terminal is None else np.asarray(cost.terminal, dtype=float)
    ref = np.zeros(n) if cost.reference is None else np.asarray(cost.reference, dtype=float)
    H, c, offset = np.zeros((d, d)), np.zeros(d), 0.0
    for k in range(1, N + 1):
        W = Q + P if k == N else Q
        r = ref if ref.ndim == 1 else ref[t + k]
        e = x0[k] - r
        H += 2 * M[k].T @ W @ M[k]
        c += 2 * M[k].T @ W @ e
        offset += float(e @ W @ e)
    return H, c, offset


def _program(cost, G: np.ndarray, h: np.ndarray, d: int, m: int, N: int,
             x0: np.ndarray | None = None, M: np.ndarray | None = None, t: int = 0
             ) -> tuple[float, np.ndarray | None]:
    free = np.full(d, np.inf)
    if isinstance(cost, QuadraticInputCost):
        R = cost.weight(m)
        H = np.kron(np.eye(N), R + R.T)
        if not cost.has_state_terms:
            return _solve_highs(d, np.zeros(d), H, G, h, -free, free)
        Hs, c, offset = _state_terms(cost, x0, M, t, N)
        value, z = _solve_highs(d, c, H + Hs, G, h, -free, free)
        return value + offset, z
    assert isinstance(cost, L1InputCost)
    w = np.tile(cost.weight(m), N)
    eye = np.eye(d)
    G2 = np.vstack([np.hstack([G, np.zeros((G.shape[0], d))]),
                    np.hstack([eye, -eye]), np.hstack([-eye, -eye])])
    h2 = np.concatenate([h, np.zeros(2 * d)])
    lower = np.concatenate([-free, np.zeros(d)])
    upper = np.concatenate([free, free])
    return _solve_highs(2 * d, np.concatenate([np.zeros(d), w]), None, G2, h2, lower, upper)


def _max_margin(G: np.ndarray, h0: np.ndarray, sh: np.ndarray, d: int) -> float:
    """``max ρ`` s.t. ``G u + ρ·sh ≤ h0`` (capped at 1e6 when no row has a margin)."""
    A = np.hstack([G, sh[:, None]])
    c = np.zeros(d + 1)
    c[-1] = -1.0
    lower = np.concatenate([np.full(d, -np.inf), [-1e6]])
    upper = np.concatenate([np.full(d, np.inf), [1e6]])
    value, _ = _solve_highs(d + 1, c, None, A, h0, lower, upper)
    return -value if np.isfinite(value) else -np.inf
