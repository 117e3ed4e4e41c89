"""The trigger-time procedure (paper Proc. 1 and Problem 2, settled in DESIGN.md §2, §3.5).

From the observed state at ``t_s`` the belief is predicted one step at a time with the planned
inputs ``u*_{t_s+k−1}``, ``k = 1, …, min(T_max, T − t_s)``. The procedure stops at the first
``k`` whose belief is not *safe* (some piece ``(P, I)`` with ``P ⊄ 𝔛_{t_s+k}^I``) and returns
the last ``k`` whose belief was safe and *determinate* (pieces overlapping with nonempty
interior give the same ``update`` there). ``τ ≥ 1`` always.

Fewer LPs: whether two pieces overlap with interior is first decided from their cached
vertices (:func:`stmpc.geometry.ops.overlap_certificate`: a separating row of one for the
other's vertices proves "no", a vertex strictly inside the other proves "yes"); only an
undecided pair costs a Chebyshev LP. The observed piece carries the corners of ``W``, so the
first prediction's split needs no LP either.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import ops
from stmpc.geometry.ops import unit_rows
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.backend import SetBackend
from stmpc.reach.belief import Belief, Piece, predict
from stmpc.reach.feasible_sets import FeasibleSets
from stmpc.reach.task_geometry import TaskGeometry


@dataclass(frozen=True, eq=False)
class TriggerResult:
    """Outcome of the trigger-time procedure at ``t_s``.

    ``tau``: the trigger interval. ``belief``: the predicted belief at ``t_s + tau``.
    ``reason``: why the search stopped — ``"T_max"``, ``"horizon"``, ``"unsafe"`` (safety
    failed at step ``unsafe_at``) or ``"numerical"`` (the prediction of step ``unsafe_at``
    failed even in its outer fallback; read as unsafe). ``indeterminate``: steps ``k`` that
    were safe but not determinate. ``beliefs``: the predicted belief of every step examined.
    """

    tau: int
    belief: Belief
    reason: str
    unsafe_at: int
    indeterminate: tuple[int, ...]
    beliefs: tuple[Belief, ...]
    elapsed: float


@dataclass(frozen=True, eq=False)
class TriggerContext:
    """What the procedure needs besides the observation: the model and the feasible sets."""

    backend: SetBackend
    geometry: TaskGeometry
    feasible_sets: FeasibleSets
    A: np.ndarray
    B: np.ndarray
    W: object


def lazy_covered(piece: Piece, members: Sequence[HPolytope], backend: SetBackend) -> bool:
    """Safety of a piece on the outer belief route (:mod:`stmpc.reach.belief`).

    First exactly: the lazy set lies in one member when its support value on every row of the
    member is within the row's offset (no approximation). Then a rejection that is a proof:
    the support points of the lazy set along every member row (and its centre) are points of
    the true piece, so one of them in no member means "not covered". Otherwise the backend's
    cover test on the piece's template polytope refined by the rows of every member (offsets =
    exact support values: an outer approximation of the piece, tight on every facet it is
    tested against), which can only answer "covered" when the true piece is. An LP failure
    reads as "not covered".
    """
    lazy = piece.lazy
    try:
        if any(lazy.inside(Q) for Q in members):
            return True
        units = [unit_rows(Q) for Q in members]
        D = np.vstack([piece.polytope.A] + [Au for Au, _, _ in units])
        _, first = np.unique(np.round(D, 12), axis=0, return_index=True)
        D = D[np.sort(first)]
        probes = lazy.support_points(D)
        if probes is not None:
            probes = np.vstack([lazy.centre, probes])
            held = np.zeros(len(probes), dtype=bool)
            for Au, bu, empty in units:
                if not empty:
                    held |= np.all(probes @ Au.T - bu <= ops.TOL, axis=1)
            if not held.all():
                return False  # a point of the true piece lies in no member: a proof
        refined = lazy.template(D)
    except SolverError:
        return False
    return backend.is_covered(refined, members)


def is_safe(belief: Sequence[Piece], t: int, context: TriggerContext) -> bool:
    """Safety: every piece ``(P, I)`` lies inside ``𝔛_t^I`` (exact cover test; on the outer
    belief route :func:`lazy_covered`)."""
    for piece in belief:
        members = context.feasible_sets.get(t, piece.indices)
        if not members:
            return False
        if piece.lazy is not None:
            if not lazy_covered(piece, members, context.backend):
                return False
        elif not context.backend.is_covered(piece.polytope, members):
            return False
    return True


def is_determinate(belief: Sequence[Piece], t: int, context: TriggerContext) -> bool:
    """Determinacy: wherever two pieces with different remaining sets overlap with interior,
    ``update_t`` gives the same result for both."""
    backend, geometry = context.backend, context.geometry
    for first, second in combinations(belief, 2):
        if first.indices == second.indices:
            continue
        try:
            certain = ops.overlap_certificate(first.polytope, second.polytope)
        except Exception:  # noqa: BLE001 - undecided: the backend's guarded LP decides
            certain = None
        if certain is False:
            continue
        overlap = backend.intersection(first.polytope, second.polytope)
        if certain is None and not backend.has_interior(overlap):
            continue
        for cell_a in geometry.update_cells(first.indices, t):
            for cell_b in geometry.update_cells(second.indices, t):
                if cell_a.outcome == cell_b.outcome:
                    continue
                region = backend.intersection(
                    backend.intersection(overlap, cell_a.polytope), cell_b.polytope
                )
                if backend.has_interior(region):
                    return False
    return True


def trigger_time(t_s: int, x: np.ndarray, indices: frozenset[int], inputs: np.ndarray,
                 context: TriggerContext, T_max: int, horizon: int, *,
                 top_down: bool = False) -> TriggerResult:
    """Proc. 1: the largest ``τ ≤ min(T_max, T − t_s)`` whose predicted belief is safe and
    determinate, with every earlier step safe; ``τ = 1`` when no step qualifies.

    ``inputs`` are the planned ``u*_{t_s:T−1}``, shape ``(T − t_s, m)``. ``top_down``: test
    determinacy from the last safe step down, stopping at the first determinate one — the
    same ``τ``, belief and reason with fewer tests; ``indeterminate`` then lists only the
    steps tested above ``τ``.
    """
    start = time.perf_counter()
    inputs = np.asarray(inputs, dtype=float).reshape(-1, context.B.shape[1])
    steps = min(T_max, horizon - t_s)
    belief: Belief = (Piece.observed(x, indices),)
    beliefs: list[Belief] = []
    tau, chosen = 0, None
    reason = "T_max" if steps == T_max else "horizon"
    unsafe_at = 0
    indeterminate: list[int] = []
    for k in range(1, steps + 1):
        try:
            belief = predict(belief, t_s + k - 1, inputs[k - 1], context.backend,
                             context.geometry, context.W, context.B, context.A)
        except SolverError:  # no outer approximation could be formed: stop as if unsafe
            if not beliefs:
                raise
            reason, unsafe_at = "numerical", k
            break
        beliefs.append(belief)
        if not is_safe(belief, t_s + k, context):
            reason, unsafe_at = "unsafe", k
            break
        if top_down:
            continue
        if is_determinate(belief, t_s + k, context):
            tau, chosen = k, belief
        else:
            indeterminate.append(k)
    if top_down:
        for k in range(len(beliefs) - (reason == "unsafe"), 0, -1):
            if is_determinate(beliefs[k - 1], t_s + k, context):
                tau, chosen = k, beliefs[k - 1]
                break
            indeterminate.insert(0, k)
    if tau == 0:
        tau, chosen = 1, beliefs[0]
    return TriggerResult(tau, chosen, reason, unsafe_at, tuple(indeterminate), tuple(beliefs),
                         time.perf_counter() - start)
