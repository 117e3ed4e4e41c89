"""Problem 1 at one ``(t, x_t, I, K)`` as a disjunctive program over the inputs (DESIGN.md §2).

Every constraint is a row ``A[r]·u ≤ β[r]`` over the flat inputs ``u ∈ R^{N·m}`` with

    β = β⁰ − margin · shift,        β⁰ = P x_t + c,

where ``shift[r] = 1`` for a predicate row at an instant ``s > t`` and ``0`` otherwise (the
observed instant has margin 0, DESIGN.md §3.6; hard rows have no margin). The rows are, in
this order: the hard rows (``x_{t+k} ∈ X``, ``u_k ∈ U`` when ``U`` is not a box), the predicate
rows of :mod:`stmpc.planning.encoding`, then the rows of the extra input disjunctions (on the
first input, or on the first ``p`` inputs: DESIGN.md §3.7, §3.10).

:class:`CompiledRows` holds what depends only on ``(scenario, t, I)``; :func:`instantiate`
adds ``x_t``, the margin and the first-input choices, and simplifies the AND–OR tree with the
row checks that need no solver: a row at the observed instant is a constant (it holds or not),
a row that no input in the bounding box of ``U`` can satisfy is false, a row every such input
satisfies is true. A disjunction with a true alternative disappears, one with a single
alternative is merged into its parent, one with none makes its parent false.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from stmpc.planning.condensed import CondensedDynamics, row_range
from stmpc.planning.encoding import Conj, FormulaEncoding

CONSTANT_TOL = 1e-9
"""A predicate at the observed instant holds when its value is ``≥ −CONSTANT_TOL``."""

ROW_TOL = 1e-9
"""Slack allowed when a row is declared always false or always true over the box of ``U``."""

MARGIN_CAP = 1e6
"""Bound on a variable margin that no row bounds."""

Alternative = tuple[np.ndarray, tuple[int, ...]]
FirstInputChoices = Sequence[Sequence[tuple[np.ndarray, np.ndarray]]]


@dataclass(frozen=True, eq=False)
class Tree:
    """A simplified AND–OR tree over row indices of the full row table.

    ``committed``: rows that must hold; ``alternatives[d]``: the alternatives of disjunction
    ``d``, each ``(rows, sub-disjunction ids)``; ``root``: the disjunctions that must hold;
    ``false_reason`` is non-empty when the tree is ``false`` (then the rest is empty).
    Sub-disjunctions have smaller ids than their parents.
    """

    committed: np.ndarray
    alternatives: tuple[tuple[Alternative, ...], ...]
    labels: tuple[str, ...]
    root: tuple[int, ...]
    false_reason: str = ""


@dataclass(eq=False)
class CompiledRows:
    """All rows of Problem 1 at ``(scenario, t, I)`` in input space (see the module docstring).

    ``A`` ``(h+R, N·m)``, ``P`` ``(h+R, n)``, ``c`` and ``shift`` ``(h+R,)``; the first
    ``n_hard`` rows are hard. ``u_min``/``u_max`` are the range of ``A[r]·u`` over the box of
    ``U`` (interval arithmetic); ``x_viol[r]`` bounds ``−coeffs·x_s + bound`` over the box of
    ``X`` for a predicate row at ``s > t`` (``+∞`` otherwise), so that ``A[r]·u − β[r] ≤
    x_viol[r] + margin`` for every ``u`` with ``x_{t+k} ∈ X``; ``x_gain[r]`` bounds
    ``coeffs·x_s − bound`` the same way. ``constant`` marks the
    predicate rows at the observed instant.
    """

    dynamics: CondensedDynamics
    encoding: FormulaEncoding
    A: np.ndarray
    P: np.ndarray
    c: np.ndarray
    shift: np.ndarray
    n_hard: int
    constant: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    x_viol: np.ndarray
    x_gain: np.ndarray
    trees: dict[bytes, Tree] = field(default_factory=dict)


def compile_rows(dynamics: CondensedDynamics, encoding: FormulaEncoding) -> CompiledRows:
    """Put the predicate rows of ``encoding`` in input space below the hard rows of ``dynamics``."""
    k = encoding.instants - dynamics.t
    if np.any(k < 0) or np.any(k > dynamics.steps):
        raise ValueError("the encoding looks at instants outside [t, T]")
    g = encoding.coeffs
    A_f = -np.einsum("rn,rnd->rd", g, dynamics.gamma[k])
    P_f = np.einsum("rn,rnj->rj", g, dynamics.phi[k])
    h = dynamics.hard_A.shape[0]
    A = np.ascontiguousarray(np.vstack([dynamics.hard_A, A_f]))
    u_min, u_max = row_range(A, dynamics.u_lower, dynamics.u_upper)
    g_min, g_max = row_range(g, dynamics.x_lower, dynamics.x_upper)
    x_viol = np.concatenate([np.full(h, np.inf),
                             np.where(k > 0, encoding.bounds - g_min, np.inf)])
    x_gain = np.concatenate([np.full(h, np.inf),
                             np.where(k > 0, g_max - encoding.bounds, np.inf)])
    return CompiledRows(
        dynamics=dynamics,
        encoding=encoding,
        A=A,
        P=np.vstack([dynamics.hard_P, P_f]),
        c=np.concatenate([dynamics.hard_c, -encoding.bounds]),
        shift=np.concatenate([np.zeros(h), (k > 0).astype(float)]),
        n_hard=h,
        constant=k == 0,
        u_min=u_min,
        u_max=u_max,
        x_viol=x_viol,
        x_gain=x_gain,
    )


@dataclass(frozen=True, eq=False)
class Problem1Instance:
    """Problem 1 ready for a solver: ``min J(u)`` s.t. ``u_lower ≤ u ≤ u_upper``,
    ``A[r]·u ≤ β[r]`` for ``r ∈ tree.committed``, and the disjunctions ``tree.root``.

    ``margin`` is ``K`` (``None`` when the margin is a decision variable, for the
    max-robustness solve; then ``β = β⁰ − margin·shift`` with the variable margin).
    ``viol0[r]`` bounds ``A[r]·u − β⁰[r]`` over every ``u`` satisfying the hard rows, so that
    ``viol0 + margin·shift`` is a valid big-M; ``slack0[r]`` bounds ``β⁰[r] − A[r]·u`` the
    same way. ``dynamics``: the condensed dynamics the rows come from (for the cost's state
    terms, :mod:`stmpc.planning.cost_terms`).
    """

    t: int
    x: np.ndarray
    margin: float | None
    A: np.ndarray
    beta0: np.ndarray
    shift: np.ndarray
    viol0: np.ndarray
    slack0: np.ndarray
    u_lower: np.ndarray
    u_upper: np.ndarray
    tree: Tree
    n_hard: int
    steps: int
    m: int
    dynamics: CondensedDynamics | None = None

    @property
    def beta(self) -> np.ndarray:
        """``β = β⁰ − K·shift`` (requires a fixed margin)."""
        if self.margin is None:
            raise ValueError("the margin is a decision variable in this instance")
        return self.beta0 - self.margin * self.shift

    @property
    def base_rows(self) -> np.ndarray:
        """Rows that must hold in every solution: the hard rows and ``tree.committed``."""
        return np.concatenate([np.arange(self.n_hard, dtype=np.int64), self.tree.committed])

    def margin_bounds(self) -> tuple[float, float]:
        """``[ρ_lo, ρ_hi]`` holding the best variable margin: over every row with a margin,
        the smallest and the largest value its predicate can take (``u ∈ box(U)``, states in
        the box of ``X``), clipped to ``±MARGIN_CAP`` (the cap when no row has a margin)."""
        shifted = self.shift > 0
        if not np.any(shifted):
            return -MARGIN_CAP, MARGIN_CAP
        lo = float(np.min(-self.viol0[shifted]))
        hi = float(np.max(self.slack0[shifted]))
        return max(lo, -MARGIN_CAP), min(hi, MARGIN_CAP)

    @property
    def n_vars(self) -> int:
        """Number of inputs ``N·m``."""
        return self.A.shape[1]


def instantiate(compiled: CompiledRows, x: np.ndarray, margin: float | None,
                first_input_choices: FirstInputChoices = (), margin_at_t: bool = False
                ) -> Problem1Instance:
    """Problem 1 at ``x_t = x`` with margin ``K = margin`` (``None``: a variable margin).

    ``margin_at_t`` (variable margin only) applies the margin at the observed instant too.
    ``first_input_choices``: disjunctions ``∨_j (G_j u_t ≤ g_j)`` with ``G_j`` ``(q_j, m)``
    (ignored at ``t = T``, where there is no input); a ``G_j`` of ``p·m`` columns acts on the
    first ``p`` inputs ``(u_t, …, u_{t+p−1})`` (the state targets of DESIGN.md §3.10).
    """
    dyn = compiled.dynamics
    x = np.asarray(x, dtype=float).reshape(-1)
    beta0 = compiled.P @ x + compiled.c
    h = compiled.n_hard
    shift = compiled.shift
    f0 = beta0[h:]
    const = compiled.constant
    if margin is None and margin_at_t:
        shift = shift.copy()
        shift[h:][const] = 1.0
        true_rows = np.zeros(f0.shape, dtype=bool)
        false_rows = np.zeros(f0.shape, dtype=bool)
    elif margin is None:
        true_rows = const & (f0 >= -CONSTANT_TOL)
        false_rows = const & ~true_rows
    else:
        beta_f = f0 - margin * shift[h:]
        true_rows = np.where(const, beta_f >= -CONSTANT_TOL,
                             compiled.u_max[h:] <= beta_f)
        false_rows = np.where(const, ~true_rows, compiled.u_min[h:] > beta_f + ROW_TOL)
    key = true_rows.tobytes() + false_rows.tobytes()
    tree = compiled.trees.get(key)
    if tree is None:
        tree = _simplify(compiled.encoding, true_rows, false_rows, h)
        if len(compiled.trees) > 4096:
            compiled.trees.clear()
        compiled.trees[key] = tree
    A = compiled.A
    viol0 = np.minimum(compiled.u_max - beta0, compiled.x_viol)
    slack0 = np.minimum(beta0 - compiled.u_min, compiled.x_gain)
    if first_input_choices and dyn.steps and not tree.false_reason:
        A, beta0, shift, viol0, slack0, tree = _with_first_input(
            compiled, A, beta0, shift, viol0, slack0, tree, first_input_choices)
    return Problem1Instance(
        t=dyn.t, x=x, margin=margin, A=A, beta0=beta0, shift=shift, viol0=viol0, slack0=slack0,
        u_lower=dyn.u_lower, u_upper=dyn.u_upper, tree=tree, n_hard=h, steps=dyn.steps,
        m=dyn.m, dynamics=dyn,
    )


# --------------------------------------------------------------------------- simplification
_TRUE = "true"
_FALSE = "false"


def _simplify(enc: FormulaEncoding, true_rows: np.ndarray, false_rows: np.ndarray,
              offset: int) -> Tree:
    """The tree of ``enc`` with the known rows removed (see the module docstring)."""
    alternatives: list[tuple[Alternative, ...]] = []
    labels: list[str] = []
    memo: dict[int, object] = {}
    reason: list[str] = []

    def conj(node: Conj) -> tuple[list[int], list[int]] | None:
        rows = []
        for r in node.rows:
            if false_rows[r]:
                reason.append(enc.row_labels[r])
                return None
            if not true_rows[r]:
                rows.append(r + offset)
        subs: list[int] = []
        for d in node.disjunctions:
            res = disj(d)
            if res is _FALSE:
                return None
            if res is _TRUE:
                continue
            if isinstance(res, tuple):  # a single alternative: merge it
                rows.extend(res[0])
                subs.extend(res[1])
            else:
                subs.append(res)
        return rows, subs

    def disj(d: int) -> object:
        if d in memo:
            return memo[d]
        alts = []
        for alt in enc.disjunctions[d].alternatives:
            res = conj(alt)
            if res is None:
                continue
            if not res[0] and not res[1]:
                memo[d] = _TRUE
                return _TRUE
            alts.append(res)
        if not alts:
            reason.append(f"no alternative of the {enc.disjunctions[d].label} can hold")
            out: object = _FALSE
        elif len(alts) == 1:
            out = (alts[0][0], alts[0][1])
        else:
            alternatives.append(tuple((np.array(sorted(set(r)), dtype=np.int64),
                                       tuple(dict.fromkeys(s))) for r, s in alts))
            labels.append(enc.disjunctions[d].label)
            out = len(alternatives) - 1
        memo[d] = out
        return out

    top = conj(enc.root)
    if top is None:
        return Tree(np.zeros(0, dtype=np.int64), (), (), (), reason[-1] if reason else "false")
    return Tree(np.array(sorted(set(top[0])), dtype=np.int64), tuple(alternatives),
                tuple(labels), tuple(dict.fromkeys(top[1])))


def _with_first_input(compiled: CompiledRows, A: np.ndarray, beta0: np.ndarray,
                      shift: np.ndarray, viol0: np.ndarray, slack0: np.ndarray, tree: Tree,
                      choices: FirstInputChoices) -> tuple:
    """Append the rows of the first-input disjunctions and add them to the root of ``tree``."""
    dyn = compiled.dynamics
    d = A.shape[1]
    m = dyn.m
    new_rows, new_beta = [], []
    alternatives = list(tree.alternatives)
    labels = list(tree.labels)
    root = list(tree.root)
    committed = [tree.committed]
    next_row = A.shape[0]
    for j, disjunction in enumerate(choices):
        alts = []
        always = False
        for G, g in disjunction:
            G = np.atleast_2d(np.asarray(G, dtype=float))
            g = np.asarray(g, dtype=float).reshape(-1)
            width = G.shape[1]
            if G.shape[0] != g.shape[0] or width % m or not m <= width <= d:
                raise ValueError(f"first-input choice {j}: G must be (q, p·{m}) with "
                                 f"1 <= p <= {d // m} and g (q,), got {G.shape} and {g.shape}")
            g_min, g_max = row_range(G, dyn.u_lower[:width], dyn.u_upper[:width])
            if np.any(g_min > g + ROW_TOL):
                continue
            keep = g_max > g
            if not np.any(keep):
                always = True
                break
            rows = np.zeros((int(keep.sum()), d))
            rows[:, :width] = G[keep]
            new_rows.append(rows)
            new_beta.append(g[keep])
            alts.append(np.arange(next_row, next_row + rows.shape[0], dtype=np.int64))
            next_row += rows.shape[0]
        if always:
            continue
        if not alts:
            empty = Tree(np.zeros(0, dtype=np.int64), (), (), (),
                         f"no alternative of first-input choice {j} is reachable within U")
            return A, beta0, shift, viol0, slack0, empty
        if len(alts) == 1:
            committed.append(alts[0])
            continue
        alternatives.append(tuple((rows, ()) for rows in alts))
        labels.append(f"first-input choice {j}")
        root.append(len(alternatives) - 1)
    if not new_rows:
        return A, beta0, shift, viol0, slack0, Tree(np.concatenate(committed),
                                                    tuple(alternatives), tuple(labels),
                                                    tuple(root))
    extra = np.vstack(new_rows)
    extra_beta = np.concatenate(new_beta)
    extra_min, extra_max = row_range(extra, dyn.u_lower, dyn.u_upper)
    return (
        np.vstack([A, extra]),
        np.concatenate([beta0, extra_beta]),
        np.concatenate([shift, np.zeros(extra.shape[0])]),
        np.concatenate([viol0, extra_max - extra_beta]),
        np.concatenate([slack0, extra_beta - extra_min]),
        Tree(np.concatenate(committed), tuple(alternatives), tuple(labels), tuple(root)),
    )
