"""The tolerance policy: every floating-point threshold that decides safety (DESIGN.md §3.9).

Floating point must never turn "exactly on the boundary" into a loss. Three rules, one
constant each (all are *distances* in state space: a row ``a·x ≤ b`` is read with ``‖a‖``):

* **Safety errs inward.** A point or a belief piece is called inside a feasible set only when
  it keeps a margin ``SAFETY_MARGIN`` from the set's boundary: members are shrunk by it,
  ``{x : a_i·x ≤ b_i − SAFETY_MARGIN‖a_i‖}``, before a cover or membership test that decides
  safety. The geometric tests themselves may err outward by at most ``GEOMETRY_TOL``
  (:data:`stmpc.geometry.ops.TOL`), which is ``SAFETY_MARGIN / 100``, so a piece called safe
  lies inside the true set with room to spare.
* **Targets are tightened.** The robust first step asks for ``A x + B u ⊕ W`` inside a member
  shrunk by ``TARGET_MARGIN`` (> ``SAFETY_MARGIN``), and Problem 1 is solved with the margin
  ``K + TARGET_MARGIN`` from ``t + 1`` on, so plans land strictly inside: the successor
  passes the inward safety test, satisfies its predicates with a positive value, and the
  sub-tasks the sets count as visited are credited by ``update``.
* **Crediting is exact.** ``update`` drops a sub-task when its witness formula has robustness
  ``≥ CREDIT_TOL = 0`` at the state (the closed semantics of DESIGN.md §3.2, the same reading
  as :func:`stmpc.semantics.robustness.task_robustness`). A state the inward membership calls
  inside the cell "B visited" is ``SAFETY_MARGIN`` deep in B, so the two readings agree; a
  state on the boundary counts as not visited, and the monotone closure of the sets
  (``I' ⊆ I ⇒ 𝔛^I ⊆ 𝔛^{I'}``) makes crediting more never unsafe for feasibility.

Observations are matched to belief pieces with ``OBSERVATION_TOL`` outward (a belief is an
outer approximation; reading it wider only keeps more pieces, and the largest remaining set
wins, DESIGN.md §3.2).
"""

from __future__ import annotations

import numpy as np

GEOMETRY_TOL = 1e-9
"""What a geometric test may err by (LP feasibility, cover remainders); ``= geometry.ops.TOL``."""

SAFETY_MARGIN = 1e-7
"""Distance a point or piece must keep inside a feasible set to be called safe."""

TARGET_MARGIN = 1e-6
"""Distance by which planning targets and the robust first step land inside their sets."""

CREDIT_TOL = 0.0
"""A sub-task is credited in ``update`` when its witness robustness is ``≥ −CREDIT_TOL``."""

OBSERVATION_TOL = 1e-7
"""Outward slack when an observed state is matched to a predicted belief piece."""

MIN_WIDTH = 1e-6
"""Smallest width (Chebyshev diameter) of ``W`` the loader accepts; a thinner ``W`` is rejected
(a lower-dimensional disturbance set makes every belief piece flat)."""


def shrink_rows(A: np.ndarray, b: np.ndarray, margin: float) -> np.ndarray:
    """``b − margin·‖A_i‖`` for the rows ``A x ≤ b``: the right-hand side of the polyhedron
    shrunk by ``margin`` (every point of the result is ``margin`` deep in the original)."""
    A = np.asarray(A, dtype=float)
    return np.asarray(b, dtype=float) - margin * np.linalg.norm(A, axis=1)


def depth(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> float:
    """Signed depth of ``x`` in ``{y : A y ≤ b}``: ``min_i (b_i − A_i x)/‖A_i‖`` (``+∞`` without
    rows; zero rows are read as ``0 ≤ b_i``)."""
    A = np.asarray(A, dtype=float)
    if A.shape[0] == 0:
        return float("inf")
    norms = np.linalg.norm(A, axis=1)
    slack = np.asarray(b, dtype=float) - A @ np.asarray(x, dtype=float)
    zero = norms < 1e-300
    values = np.where(zero, np.where(slack >= 0, np.inf, -np.inf), slack / np.where(zero, 1, norms))
    return float(np.min(values))
