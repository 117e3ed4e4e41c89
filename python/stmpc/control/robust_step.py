"""The robust first step and the inward reading of the feasible sets (DESIGN.md §3.3, §3.7, §3.9).

At ``(t, I, x)`` with ``I' = update_t(I, x)`` and ``𝔛_{t+1}^{I'} = ⋃_j S_j``, ``S_j = {y : H_j y ≤
h_j}``, the robust first step is the disjunction

    ∨_j  H_j B u ≤ h_j − h_W(H_j) − H_j A x − ε‖H_j‖          (ε = ``margin``)

(``h_W`` the support function of ``W``): every successor ``A x + B u + w``, ``w ∈ W``, lies at
least ``ε`` deep inside one member. :class:`RobustStep` builds these rows per ``(t, I')`` once
(the Pontryagin differences ``S_j ⊖ W``) and also answers the sets' own one-step controller, the
*deepest* step ``max_{u ∈ U, j} δ`` s.t. ``H_j (A x + B u) + h_W(H_j) + δ‖H_j‖ ≤ h_j``: by the
construction of the sets (DESIGN.md §3.1) its optimum is ``≥ 0`` whenever ``x ∈ 𝔛_t^I``, so a
negative optimum proves that ``x`` is outside the sets (an off-model plant).

:class:`InwardSets` is the view of the feasible sets that safety tests read: every member
shrunk by ``SAFETY_MARGIN`` (DESIGN.md §3.9), members left without interior dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import ops
from stmpc.geometry.lp import solve_lp
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.fault_log import FaultLog
from stmpc.reach.feasible_sets import FeasibleSets
from stmpc.tolerances import SAFETY_MARGIN, TARGET_MARGIN, depth, shrink_rows

FirstInputRows = list[tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class DeepestStep:
    """The sets' one-step controller at one state: ``u`` ``(m,)`` and the depth ``δ`` of the
    worst successor inside its member (``-inf`` and ``u = None`` when no member is reachable)."""

    u: np.ndarray | None
    depth: float


class RobustStep:
    """Robust-first-step rows and the deepest step for one scenario and its feasible sets."""

    def __init__(self, scenario, feasible_sets: FeasibleSets, margin: float = TARGET_MARGIN):
        self.scenario = scenario
        self.sets = feasible_sets
        self.margin = float(margin)
        self._shrunk: dict[tuple[int, frozenset[int]], list[HPolytope]] = {}
        #: Failed set operations read the safe way (:mod:`stmpc.reach.fault_log`).
        self.faults = FaultLog()

    def targets(self, t: int, indices: frozenset[int]) -> list[HPolytope]:
        """``S_j ⊖ W`` for the members of ``𝔛_t^I`` (empty differences dropped)."""
        key = (t, frozenset(indices))
        if key not in self._shrunk:
            W = self.scenario.W
            kept = []
            for S in self.sets.get(t, key[1]):
                shrunk = self.faults.guard(
                    "S ⊖ W", "target dropped", lambda S=S: ops.pontryagin_difference(S, W),
                    lambda: None)
                if shrunk is not None and not self.faults.guard(
                        "emptiness test", "target dropped", lambda P=shrunk: ops.is_empty(P),
                        lambda: True):
                    kept.append(shrunk)
            self._shrunk[key] = kept
        return self._shrunk[key]

    def choices(self, t: int, x: np.ndarray, nxt: frozenset[int], margin: float | None = None
                ) -> FirstInputRows | None:
        """The alternatives ``(G_j, g_j)`` of the robust first step from ``x`` at ``t`` into
        ``𝔛_{t+1}^{nxt}``, tightened by ``margin`` (default :attr:`margin`); ``None`` when that
        set is empty."""
        members = self.targets(t + 1, nxt)
        if not members:
            return None
        eps = self.margin if margin is None else float(margin)
        A, B = self.scenario.system.A, self.scenario.system.B
        return [(S.A @ B, shrink_rows(S.A, S.b - S.A @ (A @ x), eps)) for S in members]

    def deepest(self, t: int, x: np.ndarray, nxt: frozenset[int]) -> DeepestStep:
        """The sets' own one-step controller (module docstring): one LP per member."""
        system, U = self.scenario.system, self.scenario.U
        m = system.m
        best = DeepestStep(None, -np.inf)
        for S in self.targets(t + 1, nxt):
            norms = np.linalg.norm(S.A, axis=1)
            A_ub = np.vstack([np.hstack([S.A @ system.B, norms[:, None]]),
                              np.hstack([U.A, np.zeros((U.n_constraints, 1))])])
            b_ub = np.concatenate([S.b - S.A @ (system.A @ x), U.b])
            c = np.zeros(m + 1)
            c[-1] = -1.0
            res = self.faults.guard(
                "deepest-step LP", "member skipped",
                lambda c=c, A_ub=A_ub, b_ub=b_ub: solve_lp(c, A_ub, b_ub,
                                                      bounds=[(None, None)] * m + [(None, 1.0)]),
                lambda: None)
            if res is None or res.status != "optimal":
                continue
            u = np.asarray(res.x[:m], dtype=float)
            # the depth the returned u reaches (not the LP's own value)
            value = depth(S.A, S.b, system.A @ x + system.B @ u)
            if value > best.depth:
                best = DeepestStep(u, value)
        return best

    def successor_depth(self, t: int, x_next: np.ndarray, indices: frozenset[int]) -> float:
        """Depth of ``x_next`` inside ``𝔛_t^I`` (the largest over its members; ``-inf`` when
        the set is empty)."""
        return float(self.depths(t, np.atleast_2d(x_next), indices)[0])

    def depths(self, t: int, points: np.ndarray, indices: frozenset[int]) -> np.ndarray:
        """:meth:`successor_depth` of every row of ``points`` ``(k, n)``, shape ``(k,)``."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        best = np.full(points.shape[0], -np.inf)
        for S in self.sets.get(t, indices):
            if S.n_constraints == 0:
                return np.full(points.shape[0], np.inf)
            norms = np.linalg.norm(S.A, axis=1)
            norms = np.where(norms > 0, norms, 1.0)
            value = np.min((S.b[None, :] - points @ S.A.T) / norms, axis=1)
            best = np.maximum(best, value)
        return best


def satisfies(u: np.ndarray, choices: FirstInputRows, tol: float = 1e-9) -> bool:
    """Whether the first input ``u`` satisfies some alternative ``G u ≤ g + tol``."""
    u = np.asarray(u, dtype=float).reshape(-1)
    if not np.all(np.isfinite(u)):
        return False
    return any(bool(np.all(G @ u <= g + tol)) for G, g in choices)


class InwardSets:
    """The feasible sets as safety tests read them: ``get(t, I)`` returns every member shrunk
    by ``margin`` (DESIGN.md §3.9); a piece covered by these lies ``margin`` deep in ``𝔛_t^I``."""

    def __init__(self, sets: FeasibleSets, margin: float = SAFETY_MARGIN):
        self.sets = sets
        self.margin = float(margin)
        self.horizon = sets.horizon
        self._cache: dict[tuple[int, frozenset[int]], tuple[HPolytope, ...]] = {}
        #: Failed set operations read the safe way (:mod:`stmpc.reach.fault_log`).
        self.faults = FaultLog()

    def get(self, t: int, indices: frozenset[int]) -> tuple[HPolytope, ...]:
        """Members of ``𝔛_t^I`` shrunk by :attr:`margin` (``()`` when none keeps interior)."""
        key = (t, frozenset(indices))
        if key not in self._cache:
            out = []
            for S in self.sets.get(*key):
                inner = HPolytope(S.A, shrink_rows(S.A, S.b, self.margin))
                if not self.faults.guard("interior test", "member dropped",
                                         lambda P=inner: ops.has_interior(P), lambda: False):
                    continue
                if inner.dim <= ops.VERTEX_DIM:  # computed once here, not at every cover test
                    try:
                        inner = ops.with_vertices(inner)
                    except (ValueError, SolverError):
                        pass
                out.append(inner)
            self._cache[key] = tuple(out)
        return self._cache[key]

    def contains(self, t: int, indices: frozenset[int], x: np.ndarray) -> bool:
        """Whether ``x`` lies ``margin`` deep in ``𝔛_t^I``."""
        return self.sets.contains(t, indices, x, margin=self.margin)
