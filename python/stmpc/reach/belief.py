"""Beliefs: finite sets of pieces ``(P, I)`` (paper §II-D, Def. 3; DESIGN.md §1, §3.2).

A piece says "the state is somewhere in ``P`` and the sub-tasks ``I`` are not yet satisfied".
``predict`` is the belief prediction of Def. 3 (every piece mapped through the dynamics and
split where ``update`` differs); ``refine`` keeps the piece that explains an observation.

Direction: *outer*. Every piece is mapped exactly (``A P ⊕ {B u} ⊕ W``) and every split is
exact up to shared boundaries, so every state the system can reach lies in some predicted
piece whose remaining set is the true one. No size knob acts on beliefs (the inner
approximations of :mod:`stmpc.geometry.approx` are for feasible sets only); an observed piece
carries the corners of ``W`` (when ``W`` has them cached) so that splitting it needs no LP.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stmpc.geometry.polytope import HPolytope
from stmpc.reach.backend import SetBackend
from stmpc.reach.task_geometry import TaskGeometry


@dataclass(frozen=True, eq=False)
class Piece:
    """``(P, I)``: states in ``polytope`` with remaining set ``indices``.

    ``point`` is set (and ``polytope`` is the degenerate box around it) when the piece is a
    single observed state.
    """

    polytope: HPolytope
    indices: frozenset[int]
    point: np.ndarray | None = None

    @classmethod
    def observed(cls, x: np.ndarray, indices: frozenset[int]) -> Piece:
        """The piece ``({x}, I)`` of an observed state."""
        x = np.asarray(x, dtype=float)
        return cls(HPolytope.box(x, x), frozenset(indices), x)


Belief = tuple[Piece, ...]


def predict(belief: Sequence[Piece], t: int, u: np.ndarray, backend: SetBackend,
            geometry: TaskGeometry, W: HPolytope, B: np.ndarray, A: np.ndarray) -> Belief:
    """``pred_t^{t+1}(b, u)`` (Def. 3): the belief at ``t+1`` from the belief at ``t``.

    Each piece ``(P, I)`` is split into the update cells of ``(I, t)`` (the state at ``t``
    decides which sub-tasks it discharges), and each part ``P ∩ R`` becomes
    ``(A (P ∩ R) ⊕ {B u} ⊕ W, update_t(I, ·))``. An observed point is updated exactly and its
    successor set is ``W`` translated by ``A x + B u``.
    """
    form = geometry.form
    out: list[Piece] = []
    for piece in belief:
        if piece.point is not None:
            outcome = form.update(piece.indices, piece.point, t)
            centre = A @ piece.point + B @ np.asarray(u, dtype=float).reshape(-1)
            corners = None if W.vertices is None else W.vertices + centre
            out.append(Piece(HPolytope(W.A, W.b + W.A @ centre, vertices=corners), outcome))
            continue
        cells = geometry.update_cells(piece.indices, t)
        if len(cells) == 1 and cells[0].polytope.n_constraints == 0:
            out.append(Piece(backend.step(piece.polytope, u), cells[0].outcome))
            continue
        parts = backend.split(piece.polytope, [c.polytope for c in cells])
        if all(part is None for part in parts):
            # A piece without interior (a lower-dimensional W): split by nonempty, not by
            # full-dimensional intersections, so that no reachable state is lost.
            parts = [None if backend.is_empty(q) else q for q in
                     (backend.intersection(piece.polytope, c.polytope) for c in cells)]
        for part, cell in zip(parts, cells, strict=True):
            if part is not None:
                out.append(Piece(backend.step(part, u), cell.outcome))
    return tuple(out)


def refine(belief: Sequence[Piece], x: np.ndarray, backend: SetBackend) -> Piece | None:
    """``refine(b, x)``: the piece explaining the observed ``x`` (DESIGN.md §3.2).

    Of several pieces containing ``x`` the one with the largest remaining set is taken (never
    declare a sub-task done that may not be); ``None`` when no piece contains ``x``
    (DESIGN.md §3.4: the caller recovers from the observed history).
    """
    holding = [p for p in belief if backend.contains(p.polytope, x)]
    if not holding:
        return None
    return max(holding, key=lambda p: (len(p.indices), sorted(p.indices)))
