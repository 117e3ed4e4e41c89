"""The task's regions as H-polytopes: update cells and current-instant constraints.

For a remaining set ``I`` at instant ``t`` the state space is cut into *update cells*, the
polyhedra on which ``update_t(I, ·)`` is constant (DESIGN.md §1): with ``D`` the pending
effective U' indices and ``W_i = H¹_i ∩ H²_i``, the cell that drops exactly ``S ⊆ D`` is
``∩_{i∈S} W_i ∩ ∩_{i∈D∖S} cl(¬W_i)``. Each region is a union of polyhedra (its DNF), so a
cell is a union too; it is returned as its polyhedral members. Complements are closed, so
neighbouring cells share only their boundary (DESIGN.md §3.2).

``C_t^I`` (DESIGN.md §3.1), the constraints at ``t`` of the pending sub-formulae, is likewise
returned as the polyhedral members of ``∩_{i∈I∩𝓘_t} H_i`` (``H¹_i`` for a U').
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np

from stmpc.geometry.polytope import HPolytope
from stmpc.spec.normal_form import NormalForm
from stmpc.spec.regions import Region


@dataclass(frozen=True, eq=False)
class UpdateCell:
    """A polyhedron on which ``update_t(I, x) = outcome``."""

    polytope: HPolytope
    outcome: frozenset[int]


def region_polytopes(region: Region) -> list[HPolytope]:
    """The members ``{x : M_j x ≥ c_j}`` of a DNF region as H-polytopes (``[]`` for false)."""
    return [HPolytope(-d.coeffs, -d.bounds) for d in region.disjuncts]


def disjoint_complement(region: Region) -> list[HPolytope]:
    """``cl(Rⁿ ∖ H)`` for a DNF region ``H = ∪_j C_j`` as polyhedra with disjoint interiors.

    ``¬C_j`` for ``C_j = ∧_k (g_k ≥ 0)`` is split as ``g_1 ≤ 0``, ``g_1 ≥ 0 ∧ g_2 ≤ 0``, …
    (closed, DESIGN.md §3.2), and the complements of the members are intersected. Unlike the
    DNF of ``¬φ``, whose disjuncts overlap, a belief piece is then split into parts that do not
    overlap, so no part is predicted twice.
    """
    dim = region.dim
    pieces = [HPolytope.whole_space(dim)]
    for conj in region.disjuncts:
        if conj.n_rows == 0:
            return []
        H, h = conj.as_halfspaces()  # member: H x ≤ h
        parts = []
        for k in range(conj.n_rows):
            rows = np.vstack([H[:k], -H[k : k + 1]])
            rhs = np.concatenate([h[:k], -h[k : k + 1]])
            parts.append(HPolytope(rows, rhs))
        pieces = [_intersect_all((p, q), dim) for p in pieces for q in parts]
    return pieces


def _intersect_all(parts: tuple[HPolytope, ...], dim: int) -> HPolytope:
    if not parts:
        return HPolytope.whole_space(dim)
    return HPolytope(np.vstack([p.A for p in parts]), np.concatenate([p.b for p in parts]))


def _product(regions: list[list[HPolytope]], dim: int) -> list[HPolytope]:
    """Members of the intersection of unions: every choice of one member per union."""
    return [_intersect_all(combo, dim) for combo in product(*regions)]


class TaskGeometry:
    """Cached polyhedral views of one :class:`~stmpc.spec.normal_form.NormalForm`."""

    def __init__(self, form: NormalForm):
        self.form = form
        self._cells: dict[tuple, tuple[UpdateCell, ...]] = {}
        self._current: dict[tuple[frozenset[int], int], tuple[HPolytope, ...]] = {}

    def update_cells(self, indices: frozenset[int], t: int) -> tuple[UpdateCell, ...]:
        """The update cells of ``I`` at ``t``; a single whole-space cell when nothing can drop."""
        key = (indices, t)
        cached = self._cells.get(key)
        if cached is not None:
            return cached
        form, dim = self.form, self.form.dim
        pending = [i for i in form.pending_until(indices, t) if not form.witness_region(i).is_false]
        base = indices - form.expiring(indices, t)
        inside = {i: region_polytopes(form.witness_region(i)) for i in pending}
        outside = {i: disjoint_complement(form.witness_region(i)) for i in pending}
        cells: list[UpdateCell] = []
        for mask in range(1 << len(pending)):
            dropped = frozenset(pending[k] for k in range(len(pending)) if mask >> k & 1)
            regions = [inside[i] if i in dropped else outside[i] for i in pending]
            for polytope in _product(regions, dim):
                cells.append(UpdateCell(polytope, base - dropped))
        result = tuple(cells)
        self._cells[key] = result
        return result

    def drop_cells(self, indices: frozenset[int], t: int) -> tuple[UpdateCell, ...]:
        """Cells ``∩_{i∈S} W_i`` labelled ``I ∖ S ∖ expiring`` for every subset ``S`` of the
        pending U' indices, *without* the complements of the others.

        Where a state also lies in ``W_j`` for ``j ∉ S`` the true update drops more; the
        feasible-set recursion is still sound on these cells because it makes its sets
        monotone (``𝔛_t^J ⊇ 𝔛_t^I`` for ``J ⊆ I``, see
        :func:`stmpc.reach.feasible_sets.compute_feasible_sets`). They avoid the product of
        complement regions, which multiplies the members of the sets.
        """
        key = ("drop", indices, t)
        cached = self._cells.get(key)
        if cached is not None:
            return cached
        form = self.form
        pending = [i for i in form.pending_until(indices, t) if not form.witness_region(i).is_false]
        base = indices - form.expiring(indices, t)
        inside = {i: region_polytopes(form.witness_region(i)) for i in pending}
        cells: list[UpdateCell] = []
        for mask in range(1 << len(pending)):
            dropped = [pending[k] for k in range(len(pending)) if mask >> k & 1]
            for polytope in _product([inside[i] for i in dropped], form.dim):
                cells.append(UpdateCell(polytope, base - frozenset(dropped)))
        result = tuple(cells)
        self._cells[key] = result
        return result

    def current_constraints(self, indices: frozenset[int], t: int) -> tuple[HPolytope, ...]:
        """Members of ``C_t^I`` (whole space when no sub-task constrains instant ``t``)."""
        key = (indices, t)
        cached = self._current.get(key)
        if cached is None:
            regions = [region_polytopes(r) for r in self.form.current_constraints(indices, t)]
            cached = tuple(_product(regions, self.form.dim))
            self._current[key] = cached
        return cached
