"""Node QPs that separate into independent blocks, solved block by block (DESIGN.md §4.1).

The node QP of the branch and bound, ``min ½ uᵀHu`` s.t. ``lower ≤ u ≤ upper`` and
``A[r]·u ≤ b[r]`` for the switched-on rows, separates when the variables split into groups
``V_1 … V_c`` such that ``H[V_i, V_j] = 0`` for ``i ≠ j`` and every row of ``A`` has its
support in one group (the connected components of the graph joining two variables when a
nonzero of ``H`` or one row couples them). Then, with ``A_i`` the rows of group ``i``,

    min ½ uᵀHu = Σ_i min ½ u_iᵀ H_ii u_i   s.t.   A_i u_i ≤ b_i,

the node is infeasible exactly when one block is, and its optimum is the blocks' optima side
by side. A row of ``A`` that is zero (a predicate that no input moves) is a constant; it is
kept in the first block, whose solver decides it like any row.

Measured on the planar family of ``scripts/bench.py --section planner`` (two decoupled axes,
replaying every node QP of one search): N = 6 142 → 93 ms, N = 8 850 → 376 ms. Infeasible
nodes (89 % of the QPs there) stop at the first infeasible block, tried first where the last
infeasible node failed.
"""

from __future__ import annotations

import numpy as np

from stmpc.planning.daqp_adapter import INFEASIBLE, QPSolution, RowSwitchedQP


def components(H: np.ndarray | None, A: np.ndarray) -> list[np.ndarray]:
    """The variable groups of the module docstring, each a sorted index array; ``H`` ``(d, d)``
    (``None``: a separable objective), ``A`` ``(R, d)``. One group holds every variable when
    nothing separates.

    The connected components of the graph on the variables with an edge where ``H`` has an
    entry or a row of ``A`` holds both (``S = (A ≠ 0)ᵀ(A ≠ 0)``), grown by boolean matrix
    steps (it runs at every new instance of the rows, so no Python loop over rows). A row
    holding every variable (a state row of coupled dynamics) answers at once.
    """
    d = A.shape[1]
    support = A != 0.0
    if d <= 1 or (support.shape[0] and bool(support.all(axis=1).any())):
        return [np.arange(d)]
    as_float = support.astype(np.float32)
    linked = (as_float.T @ as_float) > 0
    if H is not None:
        linked |= np.asarray(H) != 0.0
    np.fill_diagonal(linked, True)
    labels = np.full(d, -1)
    groups = []
    for v in range(d):
        if labels[v] >= 0:
            continue
        reach = linked[v].copy()
        while True:
            grown = linked[reach].any(axis=0)
            if np.array_equal(grown, reach):
                break
            reach = grown
        labels[reach] = len(groups)
        groups.append(np.flatnonzero(reach))
    return groups


class BlockQP:
    """A row-switched node problem that separates into blocks, one solver per block; the same
    :meth:`solve` and ``solves`` (one per node) as
    :class:`~stmpc.planning.daqp_adapter.RowSwitchedQP`.

    ``make_block(cols, rows)`` builds the solver of the block over the variables ``cols`` and
    the rows ``rows`` of ``A`` (its ``solve`` takes the bounds of those rows); the default is a
    DAQP workspace of ``min ½ u_iᵀ H_ii u_i`` over the box. The value of a node is the sum
    of the blocks' values (the objective must be a sum over the blocks). ``nonnegative``:
    every block's objective is ``≥ 0`` (no linear term), which lets :meth:`solve` pass its
    ``bound`` to each block.
    """

    def __init__(self, H: np.ndarray | None, A: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray, groups: list[np.ndarray], make_block=None,
                 nonnegative: bool = False):
        d = A.shape[1]
        self._nonnegative = nonnegative
        self._without_linear = nonnegative or make_block is None
        self._d = d
        self._R = A.shape[0]
        nonzero = A != 0.0
        owner = np.zeros(A.shape[0], dtype=np.int64)  # a zero row goes to the first block
        for g, cols in enumerate(groups):
            owner[nonzero[:, cols].any(axis=1)] = g
        if make_block is None:
            self._nonnegative = True

            def make_block(cols: np.ndarray, rows: np.ndarray) -> RowSwitchedQP:
                return RowSwitchedQP(H[np.ix_(cols, cols)], np.zeros(cols.shape[0]),
                                     A[np.ix_(rows, cols)], lower[cols], upper[cols])
        self._blocks = []
        for cols in groups:
            rows = np.flatnonzero(owner == len(self._blocks))
            self._blocks.append((cols, rows, np.concatenate([cols, d + rows]),
                                 make_block(cols, rows)))
        self._first = 0
        self.solves = 0

    def set_linear(self, f: np.ndarray) -> None:
        """Replace the linear term ``f`` ``(d,)`` of every block (DAQP blocks only); the
        objective bound is passed to the blocks only while ``f = 0``."""
        f = np.asarray(f, dtype=float)
        for cols, _, _, solver in self._blocks:
            solver.set_linear(f[cols])
        self._nonnegative = self._without_linear and not np.any(f)

    def reset_count(self) -> None:
        """Start counting node solves from zero."""
        self.solves = 0

    @property
    def n_blocks(self) -> int:
        """Number of independent blocks."""
        return len(self._blocks)

    def solve(self, row_upper: np.ndarray, warm: np.ndarray | None = None,
              bound: float = np.inf) -> QPSolution:
        """As :meth:`RowSwitchedQP.solve`: ``row_upper`` ``(R,)`` (``+∞`` switches a row off),
        ``warm`` an earlier solution's ``active`` whose rows are all still switched on,
        ``bound`` (blocks built with ``nonnegative``: every block's objective is ``≥ 0``)
        handed to each block less the values of the blocks solved before it."""
        self.solves += 1
        blocks, n, first = self._blocks, len(self._blocks), self._first
        bounded = self._nonnegative and bound < np.inf
        solved = []
        for step in range(n):
            g = (first + step) % n
            cols, rows, where, solver = blocks[g]
            w = None if warm is None else warm[where]
            sol = solver.solve(row_upper[rows], w, bound) if bounded else solver.solve(
                row_upper[rows], w)
            if sol.status != 1:
                self._first = g
                return QPSolution(INFEASIBLE, np.zeros(self._d), float("nan"))
            if bounded:
                bound -= sol.value  # what the other blocks (each ≥ 0) may still add
            solved.append((cols, where, sol))
        u = np.empty(self._d)
        active = np.zeros(self._d + self._R, dtype=np.int32)
        value = 0.0
        for cols, where, sol in solved:
            u[cols] = sol.u
            value += sol.value
            if sol.active is None:
                active = None
            elif active is not None:
                active[where] = sol.active
        return QPSolution(1, u, value, active)


def node_qp(H: np.ndarray, A: np.ndarray, lower: np.ndarray, upper: np.ndarray,
            f: np.ndarray | None = None) -> RowSwitchedQP | BlockQP:
    """The node QP ``min ½ uᵀHu + fᵀu`` (``f`` ``(d,)``, zero when ``None``) over ``(A, lower,
    upper)``: a :class:`BlockQP` when it separates into two or more blocks (a linear term
    separates with them), a plain :class:`RowSwitchedQP` otherwise."""
    f = np.zeros(H.shape[0]) if f is None else np.asarray(f, dtype=float)
    groups = components(H, A)
    if len(groups) < 2:
        return RowSwitchedQP(H, f, A, lower, upper)
    return BlockQP(H, A, lower, upper, groups, lambda cols, rows: RowSwitchedQP(
        H[np.ix_(cols, cols)], f[cols], A[np.ix_(rows, cols)], lower[cols], upper[cols]),
        nonnegative=not np.any(f))
