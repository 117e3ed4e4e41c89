"""Normal form of a task, index sets, remaining sets and the index update (DESIGN.md §1).

Every task is rewritten into ``Φ = ∧_i Φ_i`` with each ``Φ_i`` either ``G[a_i,b_i] φ`` or
``φ1 U'[a_i,b_i] φ2``, by

* ``F[a,b] φ  = true U'[a,b] φ``;
* ``φ1 U[a,b] φ2 = (φ1 U'[a,b] φ2) ∧ G[0,a] φ1``.

A :class:`SubTask` keeps, for ``G``, the region ``keep`` to stay in over the window; for
``U'``, the region ``keep`` (φ1) to stay in from ``a`` up to and including the witness instant
and the region ``reach`` (φ2) to be in at the witness instant. Indices are 0-based positions in
:attr:`NormalForm.subtasks`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from stmpc.errors import SpecError
from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    StateFormula,
    Task,
    Until,
    UntilPrime,
)
from stmpc.spec.regions import Region, region_of
from stmpc.tolerances import CREDIT_TOL

RemainingSet = frozenset  # a frozenset[int] of sub-task indices not yet satisfied (Def. 1)


@dataclass(frozen=True)
class SubTask:
    """One sub-formula of the normal form (paper eq. (3)).

    ``kind == "G"``: ``G[a,b] keep``.  ``kind == "U"``: ``keep U'[a,b] reach``.
    ``source`` is the index of the task part it came from (``F``/``U`` parts give rise to one
    ``U'``; a ``U`` part also gives a ``G``).
    """

    kind: Literal["G", "U"]
    a: int
    b: int
    keep: StateFormula
    reach: StateFormula | None
    source: int

@dataclass(frozen=True)
class NormalForm:
    """The normal form ``∧_i Φ_i`` of a task over an ``n``-dimensional state.

    ``horizon`` is ``T``, the last instant of a run (``T ≥ max_i b_i``).
    """

    subtasks: tuple[SubTask, ...]
    dim: int
    horizon: int

    # ----------------------------------------------------------------- regions
    def keep_region(self, i: int) -> Region:
        """``H_i`` (G) or ``H¹_i`` (U') as a DNF region."""
        return region_of(self.subtasks[i].keep, self.dim)

    def reach_region(self, i: int) -> Region:
        """``H²_i`` of a U' sub-task as a DNF region."""
        sub = self.subtasks[i]
        if sub.kind != "U":
            raise ValueError(f"sub-task {i} is a G; it has no reach region")
        return region_of(sub.reach, self.dim)

    def witness_formula(self, i: int) -> StateFormula:
        """``φ1 ∧ φ2`` of a U' sub-task: what the state must satisfy at the witness instant."""
        sub = self.subtasks[i]
        if sub.kind != "U":
            raise ValueError(f"sub-task {i} is a G; it has no witness")
        return And((sub.keep, sub.reach))

    def witness_region(self, i: int) -> Region:
        """``H¹_i ∩ H²_i``: where a pending U' is satisfied (the update drops it there)."""
        return region_of(self.witness_formula(i), self.dim)

    def expiring(self, indices: frozenset[int], t: int) -> frozenset[int]:
        """G indices of ``indices`` whose window ends at ``t`` (``update_t`` drops them)."""
        return frozenset(
            i for i in indices if self.subtasks[i].kind == "G" and self.subtasks[i].b == t
        )

    # ----------------------------------------------------------------- index sets
    @cached_property
    def all_indices(self) -> frozenset[int]:
        """``𝓘 = {0, …, N−1}``."""
        return frozenset(range(len(self.subtasks)))

    def effective(self, t: int) -> frozenset[int]:
        """``𝓘_t = {i : a_i ≤ t ≤ b_i}``."""
        return frozenset(i for i, s in enumerate(self.subtasks) if s.a <= t <= s.b)

    def before(self, t: int) -> frozenset[int]:
        """``𝓘_{<t} = {i : b_i < t}``."""
        return frozenset(i for i, s in enumerate(self.subtasks) if s.b < t)

    def after(self, t: int) -> frozenset[int]:
        """``𝓘_{>t} = {i : t < a_i}``."""
        return frozenset(i for i, s in enumerate(self.subtasks) if t < s.a)

    def is_remaining_set(self, indices: frozenset[int], t: int) -> bool:
        """Def. 1: (i) ``𝓘_{<t} ∩ I = ∅``, (ii) ``𝓘_{>t} ⊆ I``, (iii) every effective G, and every
        U' with ``t = a_i``, is in ``I``."""
        if indices & self.before(t):
            return False
        if not self.after(t) <= indices:
            return False
        must = {
            i
            for i in self.effective(t)
            if self.subtasks[i].kind == "G" or self.subtasks[i].a == t
        }
        return must <= indices

    def remaining_sets(self, t: int) -> list[frozenset[int]]:
        """The remaining sets at ``t`` that can occur from ``𝓘`` at instant 0 (a subset of ``𝕀_t``).

        Forward enumeration: ``𝕀_0 = {𝓘}``; ``𝕀_{t+1}`` holds every :meth:`possible_updates`
        outcome that is a remaining set at ``t+1``. It is a superset of the sets actually
        reachable (witness regions are not intersected), which only adds pairs ``(t, I)`` the
        feasible-set recursion computes in vain. Sorted for determinism.
        """
        return list(self._remaining_table[t]) if 0 <= t <= self.horizon + 1 else []

    @cached_property
    def _remaining_table(self) -> list[tuple[frozenset[int], ...]]:
        table = [(self.all_indices,)]
        for t in range(self.horizon + 1):
            nxt: set[frozenset[int]] = set()
            for indices in table[t]:
                for outcome in self.possible_updates(indices, t):
                    if self.is_remaining_set(outcome, t + 1):
                        nxt.add(outcome)
            table.append(tuple(sorted(nxt, key=lambda s: (len(s), sorted(s)))))
        return table

    def possible_updates(self, indices: frozenset[int], t: int) -> list[frozenset[int]]:
        """A superset of the values ``update_t(indices, x)`` takes as ``x`` ranges over ``Rⁿ``.

        Every subset of the pending effective U' whose witness formula is not ``false`` may be
        dropped (disjoint or empty witness polyhedra are not detected), expiring G always are.
        """
        base = set(indices)
        droppable = []
        for i in sorted(indices & self.effective(t)):
            sub = self.subtasks[i]
            if sub.kind == "G" and t == sub.b:
                base.discard(i)
            elif sub.kind == "U" and not self.witness_region(i).is_false:
                droppable.append(i)
        outcomes = []
        for mask in range(1 << len(droppable)):
            dropped = {droppable[k] for k in range(len(droppable)) if mask >> k & 1}
            outcomes.append(frozenset(base - dropped))
        return outcomes

    def update(self, indices: frozenset[int], x: np.ndarray, t: int) -> frozenset[int]:
        """``update_t(I, x)`` (DESIGN.md §1): drop an effective U' when ``x ∈ H¹ ∩ H²`` (closed:
        witness robustness ``≥ −CREDIT_TOL = 0``, the reading of the task's robustness, DESIGN.md
        §3.9), drop a G at ``t = b_i``, keep everything else."""
        out = set(indices)
        for i in indices & self.effective(t):
            sub = self.subtasks[i]
            if sub.kind == "G":
                if t == sub.b:
                    out.discard(i)
            elif bool(self.witness_region(i).holds(x, tol=CREDIT_TOL)):
                out.discard(i)
        return frozenset(out)

    def pending_until(self, indices: frozenset[int], t: int) -> list[int]:
        """Effective U' indices of ``indices`` at ``t``: the ones ``update_t`` may drop."""
        return [
            i for i in sorted(indices & self.effective(t)) if self.subtasks[i].kind == "U"
        ]

    def current_constraints(self, indices: frozenset[int], t: int) -> list[Region]:
        """``C_t^I``: regions the state at ``t`` must lie in for ``I`` to stay completable —
        ``H_i`` of every effective G, ``H¹_i`` of every effective pending U' (DESIGN.md §3.1)."""
        return [self.keep_region(i) for i in sorted(indices & self.effective(t))]


def normalize(task: Task, dim: int, horizon: int | None = None) -> NormalForm:
    """The :class:`NormalForm` of ``task`` over an ``dim``-dimensional state.

    ``horizon`` defaults to the task's end ``max_i b_i``; a bound past the horizon is an error.
    """
    horizon = task.end if horizon is None else int(horizon)
    if task.end > horizon:
        raise SpecError(f"the task looks at instant {task.end}, past the horizon T = {horizon}")
    subtasks: list[SubTask] = []
    for source, part in enumerate(task.parts):
        a, b = part.interval.a, part.interval.b
        if isinstance(part, Always):
            subtasks.append(SubTask("G", a, b, part.body, None, source))
        elif isinstance(part, Eventually):
            subtasks.append(SubTask("U", a, b, TRUE, part.body, source))
        elif isinstance(part, UntilPrime):
            subtasks.append(SubTask("U", a, b, part.left, part.right, source))
        elif isinstance(part, Until):
            subtasks.append(SubTask("U", a, b, part.left, part.right, source))
            subtasks.append(SubTask("G", 0, a, part.left, None, source))
        else:  # pragma: no cover - Task validates its parts
            raise SpecError(f"not a temporal formula: {part!r}")
    form = NormalForm(tuple(subtasks), dim, horizon)
    for i in range(len(subtasks)):
        form.keep_region(i)  # validates predicate dimensions early
    return form
