"""Beliefs: finite sets of pieces ``(P, I)`` (paper §II-D, Def. 3; DESIGN.md §1, §3.2).

A piece says "the state is somewhere in ``P`` and the sub-tasks ``I`` are not yet satisfied".
``predict`` is the belief prediction of Def. 3 (every piece mapped through the dynamics and
split where ``update`` differs); ``refine`` keeps the piece that explains an observation.

Direction: *outer*, on both routes (DESIGN.md §3.1, §5a "Beliefs at scale"):

* **exact** (``n ≤ EXACT_BELIEF_DIM = 4`` and no coupled block of more than
  ``EXACT_BELIEF_BLOCK = 3`` states, :func:`belief_route`: the drone, the planar scenario, the
  3-state guarantee scenarios): every piece is mapped exactly (``A P ⊕ {B u} ⊕ W`` by the
  backend's ``step``) and every split is exact up to shared boundaries, so every state the
  system can reach lies in some predicted piece whose remaining set is the true one. An
  observed piece carries the corners of ``W`` (when cached) so that splitting it needs no LP.
* **outer** (otherwise: 6–12 states, a coupled 4-state chain): the exact set of a piece,
  ``M Q ⊕ {c} ⊕ Σ_j A^j W`` (a zonotope from an observed point, ``Q`` the part cut by an
  update cell), is held lazily by its support function
  (:class:`stmpc.geometry.lazy_sum.LazySum`: closed form for a box ``W``), and the piece's
  polytope is the *template* outer approximation ``{x : D x ≤ h(D)}`` on the axes, the rows
  of ``W`` and both signs of the rows of the update cells of ``(I, t+1)`` — every row a
  supporting half-space of the true set, so the true set lies inside. Whether a piece lies in
  an update cell (or beyond one of its facets) is decided exactly from ``h``; a piece cut by a
  cell continues from ``P̂ ∩ C`` (``P̂`` its template polytope: outer again). Safety
  (:func:`stmpc.reach.trigger.lazy_covered`) tests the lazy set against one member exactly
  and against a union on the template refined by the members' rows. The vertex and facet
  counts of the exact sets (which explode with ``n``) never appear.

``STMPC_BELIEF_ROUTE`` (``auto`` — the rule above —, ``exact`` or ``outer``) overrides the
rule, for measurements. No size knob acts on beliefs otherwise (the inner approximations of
:mod:`stmpc.geometry.approx` are for feasible sets only).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from stmpc.errors import SolverError, StmpcError
from stmpc.geometry import product
from stmpc.geometry.lazy_sum import Disturbance, LazySum
from stmpc.geometry.ops import unit_rows
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.backend import SetBackend
from stmpc.reach.task_geometry import TaskGeometry

#: Largest state dimension whose beliefs may take the exact route under ``auto``.
EXACT_BELIEF_DIM = 4
#: Largest coupled dynamics block (:func:`stmpc.geometry.product.dynamics_blocks` of ``A``,
#: ``B`` and the rows of ``W``) whose beliefs take the exact route under ``auto``.
EXACT_BELIEF_BLOCK = 3
ROUTES = ("auto", "exact", "outer")


@lru_cache(maxsize=64)
def _largest_block(key: bytes, n: int, m: int, rows: int) -> int:
    data = np.frombuffer(key, dtype=float)
    A, B = data[:n * n].reshape(n, n), data[n * n:n * n + n * m].reshape(n, m)
    WA = data[n * n + n * m:].reshape(rows, n)
    return max(len(states) for states, _ in product.dynamics_blocks(A, B, WA, np.zeros((0, m))))


def belief_route(A: np.ndarray, B: np.ndarray, W: HPolytope) -> str:
    """``"exact"`` or ``"outer"`` for the beliefs of ``x⁺ = A x + B u + w``, ``w ∈ W``.

    ``STMPC_BELIEF_ROUTE`` if set to one of them; otherwise (``auto``) ``"outer"`` exactly when
    ``n > EXACT_BELIEF_DIM`` or a coupled block has more than ``EXACT_BELIEF_BLOCK`` states (the
    exact sums then explode: a 4-state mass chain's exact prediction costs ~2 s a step), so the
    drone, the planar scenario (two 2-state blocks) and the 3-state scenarios stay exact.
    """
    route = os.environ.get("STMPC_BELIEF_ROUTE", "auto").strip().lower() or "auto"
    if route not in ROUTES:
        raise StmpcError(f"STMPC_BELIEF_ROUTE={route!r}; choose one of {', '.join(ROUTES)}")
    if route != "auto":
        return route
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    if n > EXACT_BELIEF_DIM:
        return "outer"
    key = np.concatenate([A.ravel(), B.ravel(), W.A.ravel()]).tobytes()
    return "outer" if _largest_block(key, n, m, W.n_constraints) > EXACT_BELIEF_BLOCK \
        else "exact"


@dataclass(frozen=True, eq=False)
class Piece:
    """``(P, I)``: states in ``polytope`` with remaining set ``indices``.

    ``point`` is set (and ``polytope`` is the degenerate box around it) when the piece is a
    single observed state. ``lazy`` is set on the outer route: the exact set of the piece held
    by its support function, ``polytope`` then being its template outer approximation.
    """

    polytope: HPolytope
    indices: frozenset[int]
    point: np.ndarray | None = None
    lazy: LazySum | None = None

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
    outer = belief_route(A, B, W) == "outer"
    for piece in belief:
        if piece.lazy is not None or (outer and piece.point is not None):
            out.extend(_predict_lazy(piece, t, u, backend, geometry, W, B, A))
            continue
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
        parts = _split(backend, piece.polytope, [c.polytope for c in cells])
        for part, cell in zip(parts, cells, strict=True):
            if part is not None:
                out.append(Piece(backend.step(part, u), cell.outcome))
    return tuple(out)


def _split(backend: SetBackend, piece: HPolytope, cells: list[HPolytope]
           ) -> list[HPolytope | None]:
    """``backend.split(piece, cells)``; when no part has interior (a piece without interior, a
    lower-dimensional ``W``), every nonempty intersection instead — split by nonempty, not by
    full-dimensional intersections, so that no reachable state is lost."""
    parts = backend.split(piece, cells)
    if all(part is None for part in parts):
        parts = [None if backend.is_empty(q) else q for q in
                 (backend.intersection(piece, c) for c in cells)]
    return parts


def template_rows(geometry: TaskGeometry, indices: frozenset[int], t: int, W: HPolytope
                  ) -> np.ndarray:
    """The template of a piece ``(·, I)`` at ``t`` on the outer route: the axes ``±e_i``, the
    unit rows of ``W`` and both signs of the unit rows of the update cells of ``(I, t)``
    (duplicates removed)."""
    n = W.dim
    eye = np.eye(n)
    rows = [eye, -eye, unit_rows(W)[0]]
    for cell in geometry.update_cells(indices, t):
        if cell.polytope.n_constraints:
            C = unit_rows(cell.polytope)[0]
            rows += [C, -C]
    D = np.vstack(rows)
    _, first = np.unique(np.round(D, 12), axis=0, return_index=True)
    return D[np.sort(first)]


def _lazy_parts(piece: Piece, lazy: LazySum, t: int, backend: SetBackend,
                geometry: TaskGeometry) -> list[tuple[LazySum, frozenset[int]]]:
    """The parts ``(L ∩ C, outcome)`` of a lazy piece, outer: a piece inside a cell is kept
    whole (decided exactly from its support function), a cell beyond whose facet the piece
    lies is skipped (exact), any other cell gives ``P̂ ∩ C`` (``P̂`` the piece's template
    polytope) through the backend's ``split``."""
    cells = geometry.update_cells(piece.indices, t)
    parts: list[tuple[LazySum, frozenset[int]]] = []
    undecided = []
    try:
        for cell in cells:
            C = cell.polytope
            if C.n_constraints == 0 or lazy.inside(C):
                # the cells of different outcomes have disjoint interiors: nothing else is hit
                return [(lazy, cell.outcome)]
            if lazy.beyond_any(C):
                continue
            undecided.append(cell)
    except SolverError:  # a base LP failed: every cell is left to the backend's (guarded) split
        undecided = list(cells)
    if not undecided:  # beyond every cell (within tol of their boundaries): never drop it all
        undecided = list(cells)
    split = _split(backend, piece.polytope, [c.polytope for c in undecided])
    for part, cell in zip(split, undecided, strict=True):
        if part is not None:
            parts.append((LazySum.of_polytope(part), cell.outcome))
    return parts


def _predict_lazy(piece: Piece, t: int, u: np.ndarray, backend: SetBackend,
                  geometry: TaskGeometry, W: HPolytope, B: np.ndarray, A: np.ndarray
                  ) -> list[Piece]:
    """``pred_t^{t+1}`` of one piece on the outer route (module docstring)."""
    shift = B @ np.asarray(u, dtype=float).reshape(-1)
    if piece.point is not None:
        parts = [(LazySum.point(piece.point),
                  geometry.form.update(piece.indices, piece.point, t))]
    else:
        parts = _lazy_parts(piece, piece.lazy, t, backend, geometry)
    disturbance = Disturbance.of(W)
    out = []
    for lazy, outcome in parts:
        stepped = lazy.step(A, shift, disturbance)
        try:
            polytope = stepped.template(template_rows(geometry, outcome, t + 1, W))
        except SolverError:  # a base LP failed: the backend's step of the outer part
            whole = piece.point is not None or lazy is piece.lazy
            source = piece.polytope if whole else lazy.base
            polytope = backend.step(source, u)
            stepped = LazySum.of_polytope(polytope)
        out.append(Piece(polytope, outcome, None, stepped))
    return out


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
