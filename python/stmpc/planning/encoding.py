"""The I-remaining formula of Problem 1 unrolled into linear rows and disjunctions (paper §III).

At instant ``t`` with remaining set ``I`` the formula ``Φ̂_t^I`` (paper Def. 2) is unrolled over
the absolute instants ``s ∈ [t, T]`` (DESIGN.md §2):

* ``G[a_i,b_i] φ`` (``i ∈ I``): ``φ`` at every ``s ∈ [max(a_i,t), b_i]``;
* ``φ1 U'[a_i,b_i] φ2``: ``∨_{s*} ( φ2 at s* ∧ φ1 at every s ∈ [max(a_i,t), s*] )`` over the
  witness instants ``s* ∈ [max(a_i,t), b_i]`` (an empty window is ``false``);
* a state formula at ``s`` is its exact DNF region (:func:`~stmpc.spec.regions.region_of`):
  one disjunct gives plain rows, several give a disjunction, ``true`` gives nothing.

A row ``r`` is the predicate ``coeffs[r]·x_{s_r} − bounds[r] ≥ m_{s_r}``, with the margin
``m_t = 0`` at the observed instant and ``m_s = K`` for ``s > t`` (DESIGN.md §3.6). Indices
``i ∈ I`` whose window has ended (``b_i < t``) are not part of ``Φ̂_t^I`` and add nothing.

The result is an AND–OR tree: a :class:`Conj` holds rows and disjunctions that must all hold,
a :class:`Disj` holds alternatives (:class:`Conj`) of which one must hold. The keep rows at
``s`` of a U' are shared (same row ids, same disjunction ids) by every witness ``s* ≥ s``.
Nothing here depends on ``x_t``, ``K`` or a solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.spec.normal_form import NormalForm
from stmpc.spec.regions import Region


@dataclass(frozen=True, eq=False)
class Conj:
    """``∧`` of the rows ``rows`` and of the disjunctions ``disjunctions`` (ids)."""

    rows: tuple[int, ...]
    disjunctions: tuple[int, ...]


@dataclass(frozen=True, eq=False)
class Disj:
    """``∨`` of its alternatives; ``label`` says where it comes from (for messages)."""

    alternatives: tuple[Conj, ...]
    label: str


@dataclass(frozen=True, eq=False)
class FormulaEncoding:
    """``Φ̂_t^I`` as rows ``coeffs[r]·x_{instants[r]} − bounds[r] ≥ m`` and an AND–OR tree.

    ``instants`` ``(R,)`` (absolute, in ``[t, T]``), ``coeffs`` ``(R, n)``, ``bounds`` ``(R,)``;
    ``root`` is the top conjunction, ``disjunctions[d]`` the disjunction with id ``d``;
    ``row_labels[r]`` says where row ``r`` comes from (for messages).
    Sub-disjunctions have smaller ids than the disjunctions that contain them.
    """

    t: int
    indices: frozenset[int]
    instants: np.ndarray
    coeffs: np.ndarray
    bounds: np.ndarray
    root: Conj
    disjunctions: tuple[Disj, ...]
    row_labels: tuple[str, ...]

    @property
    def n_rows(self) -> int:
        """Number of distinct rows ``R``."""
        return self.instants.shape[0]


class _Builder:
    """Collects rows (deduplicated per instant and region disjunct) and disjunctions."""

    def __init__(self, dim: int):
        self.dim = dim
        self.instants: list[np.ndarray] = []
        self.coeffs: list[np.ndarray] = []
        self.bounds: list[np.ndarray] = []
        self.labels: list[str] = []
        self.n_rows = 0
        self.rows_of: dict[tuple[int, int, int], tuple[int, ...]] = {}
        self.region_at: dict[tuple[int, int], tuple[tuple[int, ...], tuple[int, ...]]] = {}
        self.disjunctions: list[Disj] = []

    def conjunction_rows(self, region: Region, j: int, s: int, label: str) -> tuple[int, ...]:
        key = (id(region), j, s)
        if key not in self.rows_of:
            part = region.disjuncts[j]
            k = part.n_rows
            self.labels.extend([f"{label} at t={s}"] * k)
            self.instants.append(np.full(k, s, dtype=np.int64))
            self.coeffs.append(part.coeffs)
            self.bounds.append(part.bounds)
            self.rows_of[key] = tuple(range(self.n_rows, self.n_rows + k))
            self.n_rows += k
        return self.rows_of[key]

    def add_disjunction(self, alternatives: list[Conj], label: str) -> int:
        self.disjunctions.append(Disj(tuple(alternatives), label))
        return len(self.disjunctions) - 1

    def region(self, region: Region, s: int, label: str) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """``(rows, disjunctions)`` saying that ``region`` holds at instant ``s``."""
        key = (id(region), s)
        if key not in self.region_at:
            if region.is_true:
                out: tuple[tuple[int, ...], tuple[int, ...]] = ((), ())
            elif len(region.disjuncts) == 1:
                out = (self.conjunction_rows(region, 0, s, label), ())
            else:  # zero disjuncts is false: a disjunction without alternatives
                alts = [Conj(self.conjunction_rows(region, j, s, label), ())
                        for j in range(len(region.disjuncts))]
                out = ((), (self.add_disjunction(alts, f"{label} at t={s}"),))
            self.region_at[key] = out
        return self.region_at[key]


def encode_formula(form: NormalForm, indices: frozenset[int], t: int) -> FormulaEncoding:
    """Unroll ``Φ̂_t^I`` (paper Def. 2) into a :class:`FormulaEncoding` (DESIGN.md §2, §3.6)."""
    t = int(t)
    builder = _Builder(form.dim)
    root_rows: list[int] = []
    root_disj: list[int] = []
    for i in sorted(indices):
        sub = form.subtasks[i]
        start, end = max(sub.a, t), sub.b
        if end < t:
            continue
        keep = form.keep_region(i)
        if sub.kind == "G":
            for s in range(start, end + 1):
                rows, disj = builder.region(keep, s, f"G sub-task {i}")
                root_rows.extend(rows)
                root_disj.extend(disj)
            continue
        reach = form.reach_region(i)
        alternatives = []
        rows_so_far: list[int] = []
        disj_so_far: list[int] = []
        for s in range(start, end + 1):
            rows, disj = builder.region(keep, s, f"keep of U' sub-task {i}")
            rows_so_far.extend(rows)
            disj_so_far.extend(disj)
            r_rows, r_disj = builder.region(reach, s, f"reach of U' sub-task {i}")
            alternatives.append(Conj(tuple(dict.fromkeys(rows_so_far + list(r_rows))),
                                     tuple(disj_so_far) + r_disj))
        root_disj.append(builder.add_disjunction(alternatives, f"witness of U' sub-task {i}"))
    n = form.dim
    return FormulaEncoding(
        t=t,
        indices=frozenset(indices),
        instants=np.concatenate(builder.instants) if builder.instants
        else np.zeros(0, dtype=np.int64),
        coeffs=np.vstack(builder.coeffs) if builder.coeffs else np.zeros((0, n)),
        bounds=np.concatenate(builder.bounds) if builder.bounds else np.zeros(0),
        root=Conj(tuple(dict.fromkeys(root_rows)), tuple(dict.fromkeys(root_disj))),
        disjunctions=tuple(builder.disjunctions),
        row_labels=tuple(builder.labels),
    )
