"""Robust feasible sets ``𝔛_t^I`` by backward recursion (paper Def. 2, DESIGN.md §3.1).

For every instant ``t`` and every remaining set ``I`` that can occur::

    𝔛_T^I = X ∩ C_T^I ∩ R_T(I → ∅)
    𝔛_t^I = X ∩ C_t^I ∩ ⋃_{I'} ( R_t(I → I') ∩ ⋃_j RPre(S_j) ),   𝔛_{t+1}^{I'} = ⋃_j S_j

where ``C_t^I`` are the constraints at ``t`` of the pending sub-formulae, ``R_t(I → I')`` the
update cell where ``update_t(I, x) = I'`` (only remaining sets valid at ``t+1`` are kept: a U'
whose deadline passes unmet leads nowhere) and
``RPre(S) = {x : ∃u ∈ U, A x + B u ⊕ W ⊆ S}`` (exact for one polytope).

Approximation direction: *inner*. ``⋃_j RPre(S_j) ⊆ RPre(⋃_j S_j)`` (a successor set that fits
in the union but in no single member is not credited), members without interior are dropped,
members contained in another are pruned (no change to the union). No convex hull of a union
is ever taken and ``W`` enters every pre-image, so a state called safe is safe: from it a
controller that observes the state at every instant and picks ``u`` keeping every successor
inside one member of the next set completes the remaining task (closed-loop meaning,
DESIGN.md §3.1). Witness instants of U' are never fixed in advance.

Size knobs (both *inner*, so the statement above still holds; ``docs/DESIGN.md``, "Set
representation at scale"): an exact pre-image with more than ``MAX_ROWS_PER_DIM · n`` rows is
replaced by the largest homothet of a greedy template inside it
(:func:`stmpc.geometry.approx.inner_reduce`), and at most ``MAX_MEMBERS`` members are kept per
``(t, I)`` (the largest by bounding-box volume, :func:`keep_largest`). Neither acts on the drone
or the planar scenario; ``stats`` reports how often they acted and the smallest shrink factor.

Pre-image route (:func:`uses_inner_preimage`): dynamics whose coupled blocks have at most
:data:`EXACT_PREIMAGE_DIM` states get the exact ``RPre``
(:func:`stmpc.geometry.ops.preimage_robust`); larger coupled blocks (a chain of masses) an
*inner* one without vertex enumeration (:func:`stmpc.geometry.inner_preimage.preimage_inner`:
an affine image of the fixed-input pre-image, certified by LPs), so the statement above still
holds; ``stats["inner_route"]`` says which, ``stats["uncertified"]`` how often the certificate
failed and the fixed-input set was used. A member shared by several ``(t, I)`` (the monotone
closure) is pre-imaged once.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import approx, dense_lp, inner_preimage, ops, product
from stmpc.geometry.lp import maximize_many_with_duals
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.fault_log import FaultLog
from stmpc.reach.task_geometry import TaskGeometry
from stmpc.tolerances import SAFETY_MARGIN, depth

CACHE_FORMAT = 1
#: Version of :func:`compute_feasible_sets`' output, part of the cache file name: bump it whenever
#: a change to the recursion changes the sets it returns, so that no entry computed by an older
#: version is loaded.
SETS_ALGORITHM = 5

#: Size knob of the feasible sets: a robust pre-image with more than ``MAX_ROWS_PER_DIM · n``
#: rows is replaced by an inner approximation with at most that many (plus ``2n`` box rows),
#: :func:`stmpc.geometry.approx.inner_reduce`. Sound (inner, DESIGN.md §3.1); it never acts on
#: the drone or the planar scenario (at most 12 and 31 rows, against 32 and 64). Exact
#: pre-image route only by default: an inner pre-image has at most the rows of its member
#: (on the 8-state chain the knob cost ~1 s of 8 for the same sets).
MAX_ROWS_PER_DIM = 16

#: Second size knob: at most this many members per ``(t, I)`` (the largest by bounding-box
#: volume; dropping members is an inner approximation). Disjunctions (an obstacle's
#: complement) multiply the members at every step; the drone and the planar scenario never
#: reach it.
MAX_MEMBERS = 24

#: Dynamics whose largest coupled block (:func:`stmpc.geometry.product.dynamics_blocks`) has
#: at most this many states get the exact pre-image (:func:`stmpc.geometry.ops.preimage_robust`:
#: the drone, the planar and the 3-D double-integrator scenarios, all of 2-D blocks, and the
#: 3-state guarantee scenarios); larger blocks (coupled dynamics in 4+ states) with an
#: invertible ``A`` the inner one of :mod:`stmpc.geometry.inner_preimage` (one LP, no vertex
#: enumeration). ``docs/DESIGN.md`` §5a.
EXACT_PREIMAGE_DIM = 3


def uses_inner_preimage(system, U: HPolytope) -> bool:
    """Whether the recursion takes the inner pre-image route for ``system`` and ``U``
    (a coupled block of more than :data:`EXACT_PREIMAGE_DIM` states, ``A`` invertible)."""
    A = np.atleast_2d(np.asarray(system.A, dtype=float))
    B = np.asarray(system.B, dtype=float).reshape(A.shape[0], -1)
    if A.shape[0] <= EXACT_PREIMAGE_DIM or np.linalg.cond(A) > 1e10:
        return False
    blocks = product.dynamics_blocks(A, B, np.zeros((0, A.shape[0])), U.A)
    return max(len(states) for states, _ in blocks) > EXACT_PREIMAGE_DIM


@dataclass
class FeasibleSets:
    """``𝔛_t^I`` for every ``(t, I)``, each a union of H-polytopes (its *members*).

    ``members[(t, I)]`` is a tuple of polytopes; a missing key means the empty set.
    """

    horizon: int
    members: dict[tuple[int, frozenset[int]], tuple[HPolytope, ...]]
    model_hash: str = ""
    compute_time: float = 0.0
    from_cache: bool = False
    stats: dict[str, float] = field(default_factory=dict)
    #: Set operations that failed during the recursion and were read the inner way
    #: (:mod:`stmpc.reach.fault_log`); not kept in the cache.
    faults: list[str] = field(default_factory=list)

    def get(self, t: int, indices: frozenset[int]) -> tuple[HPolytope, ...]:
        """Members of ``𝔛_t^I`` (``()`` when empty or ``I`` cannot occur at ``t``)."""
        return self.members.get((t, frozenset(indices)), ())

    def contains(self, t: int, indices: frozenset[int], x: np.ndarray,
                 margin: float = SAFETY_MARGIN) -> bool:
        """Whether ``x`` lies in ``𝔛_t^I`` at least ``margin`` deep in one member (the inward
        reading of DESIGN.md §3.9; ``margin = 0`` is plain closed membership)."""
        return any(depth(p.A, p.b, x) >= margin for p in self.get(t, indices))

    @property
    def n_polytopes(self) -> int:
        """Total number of member polytopes over all ``(t, I)``."""
        return sum(len(v) for v in self.members.values())

    # ----------------------------------------------------------------- persistence
    def to_json(self) -> dict:
        """JSON-friendly form (exact floats: ``json`` writes ``repr``)."""
        return {
            "format": CACHE_FORMAT,
            "model_hash": self.model_hash,
            "horizon": self.horizon,
            "compute_time": self.compute_time,
            "sets": [
                {"t": t, "I": sorted(indices), "members": [p.to_dict() for p in polys]}
                for (t, indices), polys in sorted(
                    self.members.items(), key=lambda kv: (kv[0][0], sorted(kv[0][1]))
                )
            ],
        }

    @classmethod
    def from_json(cls, data: dict) -> FeasibleSets:
        """Inverse of :meth:`to_json`; raises ``ValueError`` on a malformed document."""
        if data.get("format") != CACHE_FORMAT:
            raise ValueError(f"unknown feasible-set cache format {data.get('format')!r}")
        members = {
            (int(entry["t"]), frozenset(int(i) for i in entry["I"])): tuple(
                HPolytope(np.array(m["A"], dtype=float).reshape(len(m["b"]), -1),
                          np.array(m["b"], dtype=float))
                for m in entry["members"]
            )
            for entry in data["sets"]
        }
        return cls(int(data["horizon"]), members, str(data["model_hash"]),
                   float(data.get("compute_time", 0.0)))


def compute_feasible_sets(scenario, progress: Callable[[int], None] | None = None,
                          max_rows: int | None = None, max_members: int | None = None,
                          inner_route: bool | None = None) -> FeasibleSets:
    """The backward recursion for ``scenario`` (:class:`~stmpc.problem.scenario.Scenario`).

    ``progress(t)`` is called after each instant is done (``T`` down to ``0``). ``max_rows``:
    the size knob (default ``MAX_ROWS_PER_DIM · n`` on the exact pre-image route, none on the
    inner one; ``0`` keeps every pre-image as computed).
    ``max_members``: at most this many members per ``(t, I)``, the largest kept
    (:func:`keep_largest`; default :data:`MAX_MEMBERS`, ``0``: no limit). ``inner_route``:
    the pre-image route (default :func:`uses_inner_preimage`; ``False`` forces the exact one).
    ``stats`` counts the pre-images, the polytopes, the pre-images reduced by the knob and the
    smallest shrink factor used (``1``: none).
    """
    start = time.perf_counter()
    form = scenario.normal_form
    geometry = TaskGeometry(form)
    system, X, U, W = scenario.system, scenario.X, scenario.U, scenario.W
    T = form.horizon
    members: dict[tuple[int, frozenset[int]], tuple[HPolytope, ...]] = {}
    preimages: dict[tuple[int, frozenset[int]], list[HPolytope]] = {}
    n_rpre = 0
    inner = uses_inner_preimage(system, U) if inner_route is None else inner_route
    if max_rows is None:  # the inner pre-image has no more rows than its member: no knob
        limit = 0 if inner else MAX_ROWS_PER_DIM * form.dim
    else:
        limit = max_rows
    member_limit = MAX_MEMBERS if max_members is None else max_members
    # the inner route's members carry no vertices: LPs even in 4-D (the coupled chain at n = 4:
    # 1.03 → 0.51 s, same sets), the exact route keeps cdd's vertices up to 4-D
    redundancy_method = "lp" if inner else "auto"
    reduced: list[float] = []
    faults = FaultLog()
    n_uncertified = 0
    by_member: dict[tuple, HPolytope | None] = {}  # pre-images by the member's content
    boxes: BoxCache = {}

    def interior(P: HPolytope) -> bool:
        return faults.guard("interior test", "no interior (dropped: inner)",
                            lambda: ops.has_interior(P), lambda: False)

    def interior_ball(P: HPolytope) -> tuple[bool, tuple | None]:
        """Whether ``P`` has interior (:func:`interior`), and its Chebyshev ball when that
        took the LP (the redundancy removal that follows reuses it)."""
        if P.vertices is not None:
            return interior(P), None
        ball = faults.guard("interior test", "no interior (dropped: inner)",
                            lambda: ops.chebyshev_ball(P), lambda: (None, -np.inf))
        return ball[1] > ops.TOL, ball

    def pre_image(S: HPolytope) -> HPolytope | None:
        nonlocal n_uncertified
        if inner:
            found = inner_preimage.preimage_inner(S, system.A, system.B, U, W)
            n_uncertified += not found.certified
            return found.polytope
        return ops.preimage_robust(S, system.A, system.B, U, W)

    def preimages_of(t: int, indices: frozenset[int]) -> list[HPolytope]:
        nonlocal n_rpre, n_uncertified
        key = (t, indices)
        if key not in preimages:
            out = []
            for S in members.get(key, ()):
                content = _content_key(S)
                if content in by_member:  # the same member in another (t + 1, I), or equal
                    if by_member[content] is not None:  # rows at another instant: the same
                        out.append(by_member[content])  # pre-image (a pure function of S)
                    continue
                pre = faults.guard("robust pre-image", "no pre-image (inner)",
                                   lambda S=S: pre_image(S), lambda: None)
                n_rpre += 1
                if pre is None:
                    continue
                if limit and pre.n_constraints > limit:
                    reduction = faults.guard("size reduction", "exact pre-image kept",
                                             lambda P=pre: approx.inner_reduce(P, limit),
                                             lambda: None)
                    if reduction is not None:
                        reduced.append(reduction.shrink)
                        pre = reduction.polytope
                keep = pre if interior(pre) else None
                by_member[content] = keep
                if keep is not None:
                    out.append(keep)
            preimages[key] = out
        return preimages[key]

    bar = None
    for t in range(T, -1, -1):
        computed: dict[frozenset[int], list[HPolytope]] = {}
        for indices in form.remaining_sets(t):
            current = [ops.intersection(X, c) for c in geometry.current_constraints(indices, t)]
            candidates: list[HPolytope] = []
            for cell in geometry.drop_cells(indices, t):
                if not form.is_remaining_set(cell.outcome, t + 1):
                    continue
                if t == T:
                    successors = [HPolytope.whole_space(form.dim)]
                else:
                    successors = preimages_of(t + 1, cell.outcome)
                for base in current:
                    here = ops.intersection(base, cell.polytope)
                    if not interior(here):
                        continue
                    for pre in successors:
                        candidate = ops.intersection(here, pre)
                        full, ball = interior_ball(candidate)
                        if full:
                            candidates.append(faults.guard(
                                "redundancy removal", "unreduced polytope kept",
                                lambda c=candidate, ball=ball: ops.remove_redundancy(
                                    c, method=redundancy_method, ball=ball),
                                lambda c=candidate: c))
            computed[indices] = candidates
        # Monotone closure: whoever can complete I can complete any J ⊆ I.
        for indices, candidates in computed.items():
            extra = [p for bigger, ps in computed.items() if bigger > indices for p in ps]
            kept = keep_largest(prune_contained(candidates + extra, faults, boxes),
                                member_limit, faults, boxes)
            if kept:
                members[(t, indices)] = tuple(kept)
        if progress is not None:
            progress(t)
        bar = _terminal_progress(bar, start, T, t)
    if bar is not None:
        bar.close()
    elapsed = time.perf_counter() - start
    sets = FeasibleSets(T, members, scenario.model_hash(), elapsed)
    sets.faults = faults.drain()
    sets.stats = {"preimages": float(n_rpre), "polytopes": float(sets.n_polytopes),
                  "reduced": float(len(reduced)), "min_shrink": min(reduced, default=1.0),
                  "faults": float(len(sets.faults)),
                  "inner_route": float(inner), "uncertified": float(n_uncertified)}
    return sets


def _content_key(P: HPolytope) -> tuple:
    """A key equal for two polytopes with bit-identical rows ``(A, b)`` (the pre-image is a
    deterministic function of them, so equal keys may share one)."""
    return (P.A.shape, P.A.tobytes(), P.b.tobytes())


#: Relative distance beyond a row at which a point of one polytope proves that it is not
#: contained in another (:func:`prune_contained`; LP maximisers are feasible to ~1e-7).
WITNESS_MARGIN = 1e-6

#: Seconds after which a feasible-set computation shows a progress bar on a terminal.
PROGRESS_AFTER = 1.0


def _terminal_progress(bar, start: float, horizon: int, t: int):
    """A ``tqdm`` bar on stderr once the computation has run :data:`PROGRESS_AFTER` s, only
    when stderr is a terminal (never in pipes, logs or tests); returns the bar (or ``None``)."""
    if bar is None:
        if time.perf_counter() - start < PROGRESS_AFTER or not _stderr_is_terminal():
            return None
        from tqdm import tqdm

        bar = tqdm(total=horizon + 1, desc="feasible sets", unit="instant", leave=False)
        bar.update(horizon - t)
    bar.update(1)
    return bar


def _stderr_is_terminal() -> bool:
    import sys

    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


#: Per polytope (by ``id``, the polytope kept alive beside it): its bounding box and the LP
#: maximisers that gave it, ``(P, lower, upper, points)``; shared by :func:`prune_contained`
#: and :func:`keep_largest` within one recursion.
BoxCache = dict[int, tuple[HPolytope, np.ndarray, np.ndarray, np.ndarray]]


def _box_and_points(p: HPolytope, faults: FaultLog, cache: BoxCache | None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lower, upper, points)`` of ``p``: its bounding box and up to ``2n`` points of ``p``
    (cached vertices, or the maximisers of the ``2n`` box LPs); a box whose LPs fail is
    ``(−∞, +∞)`` with no points."""
    if cache is not None and id(p) in cache:
        return cache[id(p)][1:]
    if p.vertices is not None and len(p.vertices):
        out = (p.vertices.min(axis=0), p.vertices.max(axis=0), p.vertices)
    else:
        n = p.dim
        unknown = (np.full(n, -np.inf), np.full(n, np.inf), np.zeros((0, n)))

        def extremes():
            if p.dim <= ops.VERTEX_DIM or ops.box_bounds(p) is not None:
                return (*ops.bounding_box(p), np.zeros((0, n)))  # closed forms, no points
            eye = np.eye(n)
            values, X, ok = dense_lp.maximize_dense(p.A, p.b, np.vstack([eye, -eye]))
            if not ok.all():  # DAQP failed on one: HiGHS for all
                values, X, _, good = maximize_many_with_duals(p.A, p.b, np.vstack([eye, -eye]))
                if not good:
                    raise SolverError("bounding-box LP did not end optimal")
            return -values[n:], values[:n], X

        out = faults.guard("bounding box", "box unknown", extremes, lambda: unknown)
    if cache is not None:
        cache[id(p)] = (p, *out)
    return out


def _boxes(polytopes: list[HPolytope], faults: FaultLog | None = None,
           cache: BoxCache | None = None
           ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Bounding boxes ``(lower, upper)``, shape ``(k, n)`` each, and each polytope's box points
    (:func:`_box_and_points`: cached vertices or LPs); a box whose LPs fail is ``(−∞, +∞)``."""
    faults = FaultLog() if faults is None else faults
    boxes = [_box_and_points(p, faults, cache) for p in polytopes]
    return (np.array([b[0] for b in boxes]), np.array([b[1] for b in boxes]),
            [b[2] for b in boxes])


def keep_largest(polytopes: list[HPolytope], limit: int, faults: FaultLog | None = None,
                 cache: BoxCache | None = None) -> list[HPolytope]:
    """At most ``limit`` members: the ones with the largest bounding-box volume.

    Dropping members of a union shrinks it, so this is a sound *inner* approximation of the
    union (DESIGN.md §3.1); the size knob :data:`MAX_MEMBERS` of the recursion.
    """
    if limit <= 0 or len(polytopes) <= limit:
        return polytopes
    lower, upper, _ = _boxes(polytopes, faults, cache)
    volume = np.sum(np.log(np.maximum(upper - lower, 1e-12)), axis=1)
    order = np.sort(np.argsort(-volume, kind="stable")[:limit])
    return [polytopes[i] for i in order]


def prune_contained(polytopes: list[HPolytope], faults: FaultLog | None = None,
                    cache: BoxCache | None = None) -> list[HPolytope]:
    """Drop every polytope contained in another of the list (the union is unchanged).

    Of two equal polytopes the first is kept. Two necessary conditions skip a pair before the
    exact test (so nothing is pruned wrongly): nested bounding boxes, and every one of the
    inner polytope's box points (vertices, or the box LPs' maximisers: points of it) inside
    the outer one — a point outside by more than :data:`WITNESS_MARGIN` proves "not
    contained". A containment test that fails reads "not contained" (both kept).
    """
    faults = FaultLog() if faults is None else faults
    points: list[np.ndarray] = []
    margins = [WITNESS_MARGIN * (1.0 + np.abs(q.b)) * np.maximum(np.linalg.norm(q.A, axis=1), 1.0)
               for q in polytopes]

    def outside(k: int, j: int) -> bool:
        """A box point of polytope ``k`` lies outside polytope ``j``: ``k ⊄ j``."""
        q = polytopes[j]
        if not len(points[k]) or not q.n_constraints:
            return False
        return bool(np.any(points[k] @ q.A.T - q.b > margins[j]))

    def subset(k: int, j: int) -> bool:
        if outside(k, j):
            return False
        return faults.guard("containment", "not contained (both kept)",
                            lambda: ops.is_subset(polytopes[k], polytopes[j], dense=True),
                            lambda: False)

    if len(polytopes) > 8:
        lower, upper, points = _boxes(polytopes, faults, cache)
        slack = 1e-7
        nested = np.all(lower[:, None, :] >= lower[None, :, :] - slack, axis=2) & \
            np.all(upper[:, None, :] <= upper[None, :, :] + slack, axis=2)
    else:
        nested = np.ones((len(polytopes), len(polytopes)), dtype=bool)
        points = [np.zeros((0, p.dim)) if p.vertices is None else p.vertices
                  for p in polytopes]
    kept: list[HPolytope] = []
    for k, p in enumerate(polytopes):
        dominated = False
        for j in np.flatnonzero(nested[k]):
            q = polytopes[j]
            if j == k:
                continue
            if q is p:  # the same object twice (monotone closure): keep the first
                if j < k:
                    dominated = True
                    break
                continue
            if subset(k, j) and (j < k or not subset(j, k)):
                dominated = True
                break
        if not dominated:
            kept.append(p)
    return kept
