"""Pictures of the robust feasible sets ``𝔛_t^I`` (paper Def. 2, DESIGN.md §3.1) and a run's
belief at ``t`` (Def. 3): the picture of why the controller may stay open loop.

At instant ``t`` every remaining set ``I`` that can occur gets a panel showing the members of
``𝔛_t^I`` (a union of polytopes) projected onto two state coordinates. With a run, its belief
at ``t`` — the pieces ``(P, I)`` predicted from the last trigger instant ``t_s < t`` with the
inputs it applied — is drawn in the panel of each piece's ``I``, together with the realised
trajectory, its trigger instants and the state ``x_t``. As long as every piece lies inside the
members of its panel (and the pieces agree on which sub-tasks they satisfy), the trigger-time
procedure lets the controller keep applying its plan without measuring.

Projection (:func:`projected_polygon`): exact for a polytope whose vertices can be enumerated
(the image of the vertices onto the two coordinates, then their convex hull); otherwise the
outer polygon ``{y : d_k·y ≤ h_P(d_k)}`` from the support function in :data:`DIRECTIONS`
directions. For ``n = 2`` and the plotted coordinates ``(0, 1)`` the picture is the set itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.plotting.trajectory import DPI, axis_label, run_arrays, run_inputs

#: Directions of the support-function fallback of :func:`projected_polygon`.
DIRECTIONS = 96
#: Members with more vertices than this in more than 3 dimensions use the support function.
MAX_VERTEX_ENUMERATION_DIM = 6
SET_COLOUR = "#4c72b0"
BELIEF_COLOUR = "#dd8452"
PATH_COLOUR = "#1f1f1f"


def _hull(points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """The convex hull of planar points, counter-clockwise (degenerate sets as they are)."""
    points = np.unique(np.round(points, 12), axis=0)
    if len(points) < 3:
        return points
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points)
    except QhullError:  # collinear: the two extreme points
        d = points - points.mean(axis=0)
        direction = np.linalg.svd(d)[2][0]
        s = d @ direction
        return points[[int(np.argmin(s)), int(np.argmax(s))]]
    return points[hull.vertices]


def projected_polygon(P: HPolytope, dims: tuple[int, int]) -> np.ndarray:
    """Vertices ``(k, 2)`` (counter-clockwise) of the projection of ``P`` onto coordinates
    ``dims``; ``k = 0`` when ``P`` is empty (module docstring: exact, or outer by support
    functions)."""
    dims = (int(dims[0]), int(dims[1]))
    V = None
    if P.dim <= MAX_VERTEX_ENUMERATION_DIM:
        try:
            V = ops.vertices(P)
        except (ValueError, RuntimeError):
            V = None
    if V is not None:
        return _hull(V[:, dims]) if len(V) else np.zeros((0, 2))
    angles = np.linspace(0.0, 2 * np.pi, DIRECTIONS, endpoint=False)
    D2 = np.c_[np.cos(angles), np.sin(angles)]
    D = np.zeros((DIRECTIONS, P.dim))
    D[:, dims[0]], D[:, dims[1]] = D2[:, 0], D2[:, 1]
    h = ops.support(P, D)
    if not np.all(np.isfinite(h)):
        return np.zeros((0, 2))
    return _hull(ops.vertices(HPolytope(D2, h)))


def belief_at(scenario, run: Any, t: int, backend=None) -> tuple[int, list]:
    """``(t_s, pieces)``: the belief of ``run`` at ``t`` predicted from its last trigger instant
    ``t_s < t`` (``t_s = t = 0`` gives the observed ``x_0``) with the inputs it applied.

    Rebuilt from the run's record (trigger instants, the remaining set at each, states and
    inputs) with :func:`stmpc.reach.belief.predict`, as the controller predicted it.
    """
    from stmpc.reach.backends import make_backend
    from stmpc.reach.belief import Piece, predict
    from stmpc.reach.task_geometry import TaskGeometry

    states, triggers = run_arrays(run)
    inputs = run_inputs(run)
    remaining = run["remaining_sets"] if isinstance(run, Mapping) else run.remaining_sets
    system = scenario.system
    earlier = [k for k, s in enumerate(triggers) if s < t] or [0]
    k = earlier[-1]
    t_s = int(triggers[k])
    indices = frozenset(int(i) for i in remaining[k]) if k < len(remaining) else \
        scenario.normal_form.all_indices
    backend = backend or make_backend("python", system.A, system.B, scenario.W)
    geometry = TaskGeometry(scenario.normal_form)
    belief = (Piece.observed(states[t_s], indices),)
    for s in range(t_s, t):
        belief = predict(belief, s, inputs[s], backend, geometry, scenario.W, system.B,
                         system.A)
    return t_s, list(belief)


def _label(indices: frozenset[int]) -> str:
    """``I = {0, 2}`` in mathtext (``∅`` for the empty set)."""
    if not indices:
        return r"$I = \emptyset$"
    return r"$I = \{" + ", ".join(str(i) for i in sorted(indices)) + r"\}$"


def _draw(ax, members, beliefs, path, triggers, t) -> None:
    """Members (blue), belief pieces (orange), trajectory, trigger dots and ``x_t`` on ``ax``."""
    from matplotlib.patches import Polygon

    for V, colour, alpha, z in [*((V, SET_COLOUR, 0.16, 1) for V in members),
                                *((V, BELIEF_COLOUR, 0.6, 3) for V in beliefs)]:
        if len(V) >= 3:
            ax.add_patch(Polygon(V, closed=True, facecolor=colour, edgecolor=colour,
                                 alpha=alpha, lw=0.9, zorder=z))
        elif len(V):
            ax.plot(V[:, 0], V[:, 1], "o-", color=colour, lw=1.2, ms=2.5, zorder=z)
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], "-", color=PATH_COLOUR, lw=0.8, alpha=0.6, zorder=2)
        ax.plot(path[triggers, 0], path[triggers, 1], "o", color=PATH_COLOUR, ms=3.5, zorder=4)
        ax.plot(path[t, 0], path[t, 1], "*", color="#c44e52", ms=10, zorder=5)


def _zoom_inset(ax, members, beliefs, path, triggers, t) -> None:
    """An inset magnifying the belief pieces (they are of the size of ``W``, far smaller than
    the sets), framed on the panel."""
    points = np.vstack([V for V in beliefs if len(V)] + [path[t:t + 1]])
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    half = np.maximum(1.6 * (points.max(axis=0) - points.min(axis=0)) / 2, 1e-3)
    inset = ax.inset_axes([0.56, 0.05, 0.41, 0.41])
    _draw(inset, members, beliefs, path, triggers, t)
    inset.set_xlim(centre[0] - half[0], centre[0] + half[0])
    inset.set_ylim(centre[1] - half[1], centre[1] + half[1])
    inset.tick_params(labelsize=5, length=2, pad=1)
    inset.set_facecolor("white")
    ax.indicate_inset_zoom(inset, edgecolor="#555555", alpha=0.8)


def plot_feasible_sets(scenario, sets, t: int, *, dims: Sequence[int] = (0, 1),
                       run: Any | None = None, units: Mapping[str, str] | None = None,
                       title: str | None = None, columns: int = 3):
    """One panel per remaining set ``I`` at ``t``: the members of ``𝔛_t^I`` projected onto
    the state coordinates ``dims``, with ``run``'s belief at ``t``, its trajectory, trigger
    instants and ``x_t`` when given (module docstring). ``sets``: the
    :class:`~stmpc.reach.feasible_sets.FeasibleSets` of ``scenario``. Returns the figure.
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    n, T = scenario.system.n, scenario.horizon
    dims = (int(dims[0]), int(dims[1]))
    if not (0 <= t <= T):
        raise ValueError(f"t = {t} is outside 0..{T}")
    if len(set(dims)) != 2 or not all(0 <= d < n for d in dims):
        raise ValueError(f"dims must be two different state indices in 0..{n - 1}, got {dims}")
    panels = list(scenario.normal_form.remaining_sets(t))
    pieces, t_s = [], None
    if run is not None:
        t_s, pieces = belief_at(scenario, run, t)
        panels += [p.indices for p in pieces if p.indices not in panels]
    panels.sort(key=lambda s: (-len(s), sorted(s)))
    count = max(len(panels), 1)
    cols = min(columns, count)
    rows = -(-count // cols)
    fig = Figure(figsize=(max(3.4 * cols + 0.4, 6.4), 3.0 * rows + 1.1), dpi=DPI,
                 layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False).ravel())
    polygons = {rem: [projected_polygon(P, dims) for P in sets.get(t, rem)] for rem in panels}
    beliefs = {rem: [projected_polygon(p.polytope, dims) for p in pieces if p.indices == rem]
               for rem in panels}
    path, triggers = None, []
    if run is not None:
        states, trig = run_arrays(run)
        path, triggers = states[:, dims], [int(k) for k in trig]
    # common limits; the set of "nothing remains" (all of X, often huge) does not set them
    framed = [rem for rem in panels if rem] or panels
    drawn = [V for rem in framed for V in polygons[rem] + beliefs[rem] if len(V)]
    drawn += [V for rem in panels for V in beliefs[rem] if len(V)]
    if path is not None:
        drawn.append(path)
    allpts = np.vstack(drawn) if drawn else np.zeros((1, 2))
    low, high = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.06 * np.maximum(high - low, 1e-3)
    names = scenario.state_names
    for ax, rem in zip(axes, panels, strict=False):
        members = polygons[rem]
        _draw(ax, members, beliefs[rem], path, triggers, t)
        if any(len(V) for V in beliefs[rem]):
            _zoom_inset(ax, members, beliefs[rem], path, triggers, t)
        empty = "" if members else " (empty)"
        ax.set_title(f"{_label(rem)}: {len(members)} member"
                     f"{'s' if len(members) != 1 else ''}{empty}", fontsize=9)
        ax.set_xlim(low[0] - pad[0], high[0] + pad[0])
        ax.set_ylim(low[1] - pad[1], high[1] + pad[1])
        ax.set_xlabel(axis_label(names[dims[0]], units))
        ax.set_ylabel(axis_label(names[dims[1]], units))
        ax.grid(True, alpha=0.3, zorder=0)
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    handles = [Patch(facecolor=SET_COLOUR, edgecolor=SET_COLOUR, alpha=0.3,
                     label=rf"members of $\mathfrak{{X}}_{{{t}}}^I$")]
    if run is not None:
        handles += [
            Patch(facecolor=BELIEF_COLOUR, alpha=0.6,
                  label=f"belief at t = {t} (predicted from t = {t_s})"),
            Line2D([], [], color=PATH_COLOUR, lw=0.8, marker="o", ms=3.5,
                   label="run (dots: trigger instants)"),
            Line2D([], [], color="#c44e52", marker="*", ls="", ms=9, label=f"$x_{{{t}}}$"),
        ]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(2 * cols, len(handles)),
               fontsize=8, frameon=False)
    projection = "" if n == 2 else (f"\nprojected onto ({names[dims[0]]}, {names[dims[1]]}): "
                                    "feasible for some value of the other states")
    fig.suptitle(title or rf"{scenario.name}: robust feasible sets $\mathfrak{{X}}_{{{t}}}^I$"
                 f" at t = {t}{projection}", fontsize=10)
    return fig


def subtask_legend(scenario) -> str:
    """One line per sub-task of the normal form, ``"i: G [a, b] φ"`` (for captions)."""
    from stmpc.spec.printing import format_state_formula

    names, out = scenario.state_names, []
    for i, sub in enumerate(scenario.normal_form.subtasks):
        if sub.kind == "G":
            out.append(f"{i}: G[{sub.a},{sub.b}] {format_state_formula(sub.keep, names)}")
        else:
            out.append(f"{i}: ({format_state_formula(sub.keep, names)}) U'[{sub.a},{sub.b}] "
                       f"({format_state_formula(sub.reach, names)})")
    return "\n".join(out)
