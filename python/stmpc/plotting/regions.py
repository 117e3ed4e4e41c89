"""Named regions of a scenario as boxes in the (time, state) plane, for Fig.-1 plots.

A named region (``scenario.regions``: name → state-formula text over the state names) is
drawn on the panel of state ``x_k`` when it is an interval ``lower ≤ x_k ≤ upper`` (one DNF
disjunct whose predicates involve ``x_k`` only; a side may be infinite); below, ``x_1`` stands
for the state of the panel. Its time extent is the union of the
windows of the sub-formulae of the task's normal form that use it — a sub-formula *uses* the
region when its ``keep`` or ``reach`` formula is the same interval on ``x_1`` — with
overlapping or touching windows merged: ``G[a,b] φ`` and ``F[a,b] φ`` give ``[a, b]``,
``φ1 U'[a,b] φ2`` gives ``[a, b]`` to both, and ``φ1 U[a,b] φ2`` gives φ1 ``[0, b]``
(``U'[a,b]`` plus ``G[0,a]``, DESIGN.md §1). Regions no sub-formula uses are not drawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stmpc.spec.ast import StateFormula, TrueFormula
from stmpc.spec.regions import region_of

#: Two interval ends closer than this are the same.
TOLERANCE = 1e-9


@dataclass(frozen=True)
class RegionBox:
    """Region ``name``: ``lower ≤ x_1 ≤ upper`` over the instants of each ``[a, b]`` of
    ``windows`` (sorted, disjoint)."""

    name: str
    lower: float
    upper: float
    windows: tuple[tuple[int, int], ...]


def first_state_interval(formula: StateFormula, dim: int) -> tuple[float, float] | None:
    """``(lower, upper)`` when ``formula`` is ``lower ≤ x_1 ≤ upper`` (ends may be ``±inf``),
    ``None`` when it is not such an interval, is empty, or is ``true``."""
    return state_interval(formula, dim, 0)


def state_interval(formula: StateFormula, dim: int, state: int) -> tuple[float, float] | None:
    """``(lower, upper)`` when ``formula`` is ``lower ≤ x_k ≤ upper`` for ``k = state`` (ends
    may be ``±inf``), ``None`` when it is not such an interval, is empty, or is ``true``."""
    if isinstance(formula, TrueFormula):
        return None
    region = region_of(formula, dim)
    if len(region.disjuncts) != 1:
        return None
    conj = region.disjuncts[0]
    lower, upper = -math.inf, math.inf
    others = np.arange(dim) != state
    for coeffs, bound in zip(conj.coeffs, conj.bounds, strict=True):
        if np.any(coeffs[others] != 0):
            return None
        c = float(coeffs[state])
        if c == 0.0:
            if bound > 0:  # 0 >= bound fails everywhere
                return None
            continue
        value = float(bound) / c  # c·x_1 >= bound
        if c > 0:
            lower = max(lower, value)
        else:
            upper = min(upper, value)
    if conj.n_rows == 0 or lower > upper + TOLERANCE:
        return None
    return lower, upper


def same_interval(first: tuple[float, float], second: tuple[float, float]) -> bool:
    """Whether two intervals have the same ends (relative tolerance :data:`TOLERANCE`)."""
    return all(
        (math.isinf(p) and p == q) or abs(p - q) <= TOLERANCE * max(1.0, abs(p))
        for p, q in zip(first, second, strict=True)
    )


def _merge(windows: list[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    out: list[list[int]] = []
    for a, b in sorted(windows):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return tuple((a, b) for a, b in out)


def formula_windows(scenario) -> list[tuple[StateFormula, tuple[int, int]]]:
    """``(formula, (a, b))`` for the ``keep`` (unless ``true``) and ``reach`` formula of every
    sub-task of ``scenario.normal_form``."""
    out = []
    for sub in scenario.normal_form.subtasks:
        if not isinstance(sub.keep, TrueFormula):
            out.append((sub.keep, (sub.a, sub.b)))
        if sub.kind == "U" and sub.reach is not None:
            out.append((sub.reach, (sub.a, sub.b)))
    return out


def region_boxes(scenario, state: int = 0) -> list[RegionBox]:
    """The drawable named regions of ``scenario`` (module docstring) on the state of index
    ``state`` (default the first), in the order of ``scenario.regions``."""
    from stmpc.spec.parser import parse_state_formula

    dim = scenario.system.n
    used = []
    for formula, window in formula_windows(scenario):
        interval = state_interval(formula, dim, state)
        if interval is not None:
            used.append((interval, window))
    boxes = []
    for name, text in scenario.regions.items():
        interval = state_interval(parse_state_formula(text, scenario.state_names), dim, state)
        if interval is None:
            continue
        windows = [w for other, w in used if same_interval(interval, other)]
        if windows:
            boxes.append(RegionBox(name, interval[0], interval[1], _merge(windows)))
    return boxes
