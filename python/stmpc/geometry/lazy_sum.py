"""Lazy affine Minkowski sums ``M Q ⊕ {c} ⊕ Σ_j M_j W`` held by their support function
(DESIGN.md §3.1, §5a "Beliefs at scale").

After ``k`` steps of ``x⁺ = A x + B u + w`` from an observed state ``x`` the exact belief is
``A^k x + Σ_{j<k} A^j (B u_{k−1−j}) ⊕ ⊕_{j<k} A^j W`` — a zonotope when ``W`` is a box, whose
facet and vertex counts explode with ``n`` (``C(kn, n−1)`` facet pairs). Its support function
is exact and additive and costs no set operation at all:

    h(a) = a·c + Σ_j h_W(M_jᵀ a)   (+ h_Q(Mᵀ a) when a base polytope ``Q`` is present),

closed form for a box ``W`` (``h = a·w_c + ‖Gᵀ a‖₁`` with the generators ``G = [A^j diag(r)]``),
one matrix product for a ``W`` with cached vertices, warm-started LPs otherwise; the base
``Q`` (the part of a belief piece cut by an update cell) costs one LP per direction.

:class:`LazySum` is that description. :meth:`LazySum.template` gives the H-polytope
``{x : D x ≤ h(D)}`` for a matrix of template directions ``D`` — an **outer** approximation
of the true set (each row is a supporting half-space of it, so the true set lies in their
intersection), tight in every template direction; :meth:`LazySum.inside` decides
``L ⊆ {x : A x ≤ b}`` *exactly* (row by row: ``h(A_i) ≤ b_i``), with no approximation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry.lp import maximize_many
from stmpc.geometry.ops import TOL, box_bounds, support, unit_rows
from stmpc.geometry.polytope import HPolytope

#: Relative outward slack added to template offsets: floating-point rounding of ``h(D)`` must
#: not move a supporting half-space inward (the template is an *outer* approximation).
TEMPLATE_SLACK = 1e-12


@dataclass(frozen=True, eq=False)
class Disturbance:
    """``W`` prepared once: centre and generators when it is a box, else the set itself."""

    W: HPolytope
    centre: np.ndarray | None
    generators: np.ndarray | None

    @classmethod
    def of(cls, W: HPolytope) -> Disturbance:
        """``W`` with its box form (centre, nonzero half-width columns) when it is a box."""
        box = box_bounds(W)
        if box is None or np.any(box[0] > box[1]):
            return cls(W, None, None)
        lower, upper = box
        half = (upper - lower) / 2
        G = np.diag(half)[:, half > 0]
        return cls(W, (lower + upper) / 2, G)


@dataclass(frozen=True, eq=False)
class LazySum:
    """``{M q + c + Σ_j M_j w_j + G z : q ∈ Q, w_j ∈ W, ‖z‖_∞ ≤ 1}`` held implicitly.

    ``base`` is ``Q`` (``None``: no base, the set is a point plus the sums), ``base_map`` is
    ``M``; ``generators`` ``G`` ``(n, g)`` collect the images of a box ``W``; ``maps`` the
    matrices ``M_j`` of the images of a non-box ``W`` (``disturbance.W``).
    """

    centre: np.ndarray
    generators: np.ndarray
    base: HPolytope | None = None
    base_map: np.ndarray | None = None
    maps: tuple[np.ndarray, ...] = ()
    disturbance: Disturbance | None = None

    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return self.centre.shape[0]

    @classmethod
    def point(cls, x: np.ndarray) -> LazySum:
        """The single state ``{x}``."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return cls(x, np.zeros((x.size, 0)))

    @classmethod
    def of_polytope(cls, Q: HPolytope) -> LazySum:
        """``Q`` itself (a base with the identity map, no sums)."""
        n = Q.dim
        return cls(np.zeros(n), np.zeros((n, 0)), Q, np.eye(n))

    def step(self, A: np.ndarray, shift: np.ndarray, W: Disturbance) -> LazySum:
        """``A L ⊕ {shift} ⊕ W`` (exact: the description grows by one term)."""
        centre = A @ self.centre + shift
        generators = A @ self.generators
        maps = tuple(A @ M for M in self.maps)
        if W.centre is not None:
            centre = centre + W.centre
            generators = np.hstack([generators, W.generators])
        else:
            maps = maps + (np.eye(self.dim),)
        base_map = None if self.base is None else A @ self.base_map
        return LazySum(centre, generators, self.base, base_map, maps, W)

    def support(self, D: np.ndarray) -> np.ndarray:
        """``h(d) = max_{x ∈ L} d·x`` for the rows of ``D`` ``(k, n)``, exact.

        ``−inf`` everywhere when the base is empty; raises
        :class:`~stmpc.errors.SolverError` when a base or ``W`` LP fails.
        """
        D = np.atleast_2d(np.asarray(D, dtype=float))
        h = D @ self.centre + np.abs(D @ self.generators).sum(axis=1)
        for M in self.maps:
            h = h + support(self.disturbance.W, D @ M)
        if self.base is not None:
            h = h + support(self.base, D @ self.base_map)
        return h

    def support_points(self, D: np.ndarray) -> np.ndarray | None:
        """Points of ``L`` attaining ``h(d)`` for the rows of ``D`` (closed form
        ``c + G sign(Gᵀd)``), or ``None`` when ``L`` has a base or a non-box ``W`` term (their
        maximisers would need LPs). Every returned point lies in ``L``."""
        if self.base is not None or self.maps:
            return None
        D = np.atleast_2d(np.asarray(D, dtype=float))
        return self.centre + np.sign(D @ self.generators) @ self.generators.T

    def template(self, D: np.ndarray) -> HPolytope:
        """``{x : D x ≤ h(D)}`` (with :data:`TEMPLATE_SLACK`): an outer approximation of ``L``,
        tight along every row of ``D``."""
        D = np.atleast_2d(np.asarray(D, dtype=float))
        h = self.support(D)
        if np.any(h == -np.inf):
            return HPolytope.empty(self.dim)
        return HPolytope(D, h + TEMPLATE_SLACK * (1.0 + np.abs(h)))

    def inside(self, P: HPolytope, tol: float = TOL) -> bool:
        """Exactly whether ``L ⊆ P`` (up to ``tol`` on unit rows): ``h(A_i) ≤ b_i + tol``.

        With a base, one warm-started LP per row of ``P``, the tightest first, stopping at
        the first row exceeded; raises :class:`~stmpc.errors.SolverError` when an LP fails.
        """
        A, b, empty = unit_rows(P, tol)
        if empty:
            return False
        if A.shape[0] == 0:
            return True
        if self.base is None:
            return bool(np.all(self.support(A) <= b + tol))
        cheap = LazySum(self.centre, self.generators, None, None, self.maps, self.disturbance)
        rest = b - cheap.support(A)  # h(A_i) ≤ b_i ⟺ h_MQ(A_i) ≤ b_i − h_rest(A_i)
        D = A @ self.base_map
        if self.base.vertices is not None:
            return bool(np.all(support(self.base, D) <= rest + tol))
        order = np.argsort(rest)  # tightest rows first: a violation shows early
        values, statuses = maximize_many(self.base.A, self.base.b, D[order],
                                         stop_above=rest[order] + tol)
        if "skipped" in statuses or np.any(values > rest[order] + tol):
            return False  # an optimum above its offset: a true witness
        if "error" in statuses:
            raise SolverError("containment LP failed")
        return True

    def beyond_any(self, P: HPolytope, tol: float = TOL) -> bool:
        """Whether ``L`` lies beyond one facet of ``P``, in ``{x : a_i·x ≥ b_i − tol}`` for a
        unit row ``a_i`` (exact: ``−h(−a_i) ≥ b_i − tol``; then ``L ∩ P`` has no interior)."""
        A, b, empty = unit_rows(P, tol)
        if empty:
            return True
        if A.shape[0] == 0:
            return False
        return bool(np.any(-self.support(-A) >= b - tol))
