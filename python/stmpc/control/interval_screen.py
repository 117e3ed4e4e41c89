"""A cheap upper bound on the trigger procedure's interval for a candidate plan (DESIGN.md
§3.10), so that the interval-aware search judges only the candidates that can still win.

The belief the trigger procedure predicts is an *outer* one: every state the plant can reach
lies in a predicted piece whose remaining set contains the true one (``reach/belief.py``; a
sound coarsening only enlarges the pieces and the remaining sets). Follow one disturbance
sequence ``w_0, w_1, …`` from the observed ``x`` with the planned inputs,

    x_{j+1} = A x_j + B u_j + w_j,     J_1 = update_t(I, x),  J_{j+1} = the outcome of the
                                        update cell of (J_j, t + j) that holds x_j,

and let ``s`` be the first step at which ``x_s`` lies outside every member of the inward sets
``𝔛_{t+s}^{J_s}`` (DESIGN.md §3.9) — or that set is empty. The piece holding ``x_s`` then is not
covered, so the belief at step ``s`` is not safe, the procedure stops at ``s`` or before, and
its interval is at most ``max(1, s − 1)``.

Boundaries decide nothing: each ``w_j`` lies ``ρ > 0`` deep in ``W`` (the vertices of ``W``
pulled towards its Chebyshev centre), so ``x_{j+1}`` is ``ρ`` deep in its predicted piece;
``x_j`` must lie :data:`SCREEN_DEPTH` deep in its update cell (so the piece's part there has
interior and is kept) and ``SCREEN_DEPTH`` outside every member (far beyond the cover test's
tolerance). A sequence whose state comes closer than that to a cell's boundary proves nothing
from there on. The screen never proves a step unsafe that the procedure calls safe; it may
miss unsafe steps (then the candidate is judged as before).
"""

from __future__ import annotations

import numpy as np

from stmpc.geometry import ops
from stmpc.reach.trigger import TriggerContext

#: Distance (state units) by which a screened state must lie inside its update cell and
#: outside every member of the inward sets; ≫ the geometric tests' tolerance.
SCREEN_DEPTH = 1e-6

#: How far the screened disturbances are pulled from ``W``'s vertices towards its centre.
SCREEN_PULL = 0.05


def screen_disturbances(W) -> list[np.ndarray]:
    """The constant disturbances the screen follows: ``W``'s vertices pulled by
    :data:`SCREEN_PULL` towards its Chebyshev centre, and the centre itself."""
    centre, _ = ops.chebyshev_ball(W)
    centre = np.asarray(centre, dtype=float)
    out = [centre + (1.0 - SCREEN_PULL) * (np.asarray(v, dtype=float) - centre)
           for v in ops.vertices(W)]
    return out + [centre]


def _stacked(polytopes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit rows ``(a_i/‖a_i‖, b_i/‖a_i‖)`` of several polytopes stacked, with the index of each
    polytope's first row (for ``np.minimum.reduceat``): :func:`stmpc.tolerances.depth` for
    many at once (a polytope without rows: depth ``+∞``; a zero row ``0 ≤ b < 0``: ``−∞``)."""
    rows, rhs, starts, count = [], [], [], 0
    for P in polytopes:
        A, b = np.asarray(P.A, dtype=float), np.asarray(P.b, dtype=float)
        n = A.shape[1]
        norms = np.linalg.norm(A, axis=1)
        zero = norms < 1e-300
        if np.any(b[zero] < 0):
            A, b = np.zeros((1, n)), np.array([-np.inf])
        else:
            A, b = A[~zero] / norms[~zero, None], b[~zero] / norms[~zero]
            if A.shape[0] == 0:
                A, b = np.zeros((1, n)), np.array([np.inf])
        starts.append(count)
        count += A.shape[0]
        rows.append(A)
        rhs.append(b)
    return np.vstack(rows), np.concatenate(rhs), np.asarray(starts, dtype=int)


def _depths(stacked, points: np.ndarray) -> np.ndarray:
    """The depth of each row of ``points`` ``(k, n)`` in each polytope of :func:`_stacked`:
    shape ``(polytopes, k)``."""
    A, b, starts = stacked
    return np.minimum.reduceat(b[:, None] - A @ points.T, starts, axis=0)


class IntervalScreen:
    """The screen of the module docstring for one trigger context; the stacked rows of the
    inward sets and of the update cells are cached per ``(t, I)``."""

    def __init__(self, context: TriggerContext):
        self.context = context
        self.disturbances = screen_disturbances(context.W)
        self._members: dict[tuple[int, frozenset[int]], tuple | None] = {}
        self._cells: dict[tuple[int, frozenset[int]], tuple] = {}

    def _members_of(self, t: int, remaining: frozenset[int]):
        key = (t, remaining)
        if key not in self._members:
            members = self.context.feasible_sets.get(t, remaining)
            self._members[key] = _stacked(members) if members else None
        return self._members[key]

    def _cells_of(self, t: int, remaining: frozenset[int]):
        key = (t, remaining)
        if key not in self._cells:
            cells = self.context.geometry.update_cells(remaining, t)
            self._cells[key] = (_stacked([c.polytope for c in cells]),
                                [c.outcome for c in cells])
        return self._cells[key]

    def unsafe_step(self, t: int, x: np.ndarray, indices: frozenset[int], inputs: np.ndarray,
                    steps: int) -> int | None:
        """The first step ``s ≤ steps`` at which one of :attr:`disturbances` (held constant)
        proves the predicted belief unsafe (module docstring), or ``None``. The trigger
        procedure's interval for ``inputs`` ``(T − t, m)`` is then at most ``max(1, s − 1)``.
        The sequences are followed together, so the first proof is at the smallest step."""
        context = self.context
        A, B = context.A, context.B
        inputs = np.asarray(inputs, dtype=float).reshape(-1, B.shape[1])
        x = np.asarray(x, dtype=float).reshape(-1)
        W = np.asarray(self.disturbances)
        states = (A @ x + B @ inputs[0])[None, :] + W
        remaining = [context.geometry.form.update(frozenset(indices), x, t)] * len(W)
        for s in range(1, steps + 1):
            groups: dict[frozenset[int], list[int]] = {}
            for i, J in enumerate(remaining):
                groups.setdefault(J, []).append(i)
            follow, after = [], []
            for J, rows in groups.items():
                points = states[rows]
                members = self._members_of(t + s, J)
                if members is None or np.any(np.all(_depths(members, points) <= -SCREEN_DEPTH,
                                                    axis=0)):
                    return s
                if s == steps:
                    continue
                stacked, outcomes = self._cells_of(t + s, J)
                inside = _depths(stacked, points) >= SCREEN_DEPTH
                for k, i in enumerate(rows):
                    cell = np.flatnonzero(inside[:, k])
                    if cell.size == 1:  # else on a boundary: it proves nothing further
                        follow.append(i)
                        after.append(outcomes[int(cell[0])])
            if not follow:
                return None
            states = states[follow] @ A.T + B @ inputs[s] + W[follow]
            W = W[follow]
            remaining = after
        return None
