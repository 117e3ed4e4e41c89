"""Polytopes and the exact operations on them (DESIGN.md §3.1, §5).

:class:`HPolytope` is the one set representation; :mod:`.ops` holds the exact operations
(LPs through HiGHS in :mod:`.lp`, vertex/facet conversion through pycddlib in
:mod:`.cdd_adapter`), :mod:`.cover` the region algebra on unions (difference, exact cover test).
"""

from stmpc.geometry.cover import difference, is_covered, union_difference
from stmpc.geometry.lp import LPResult, maximize_many, solve_lp
from stmpc.geometry.ops import (
    affine_map,
    bounding_box,
    box_bounds,
    chebyshev_ball,
    clip,
    contains_point,
    from_vertices,
    has_interior,
    intersection,
    is_empty,
    is_subset,
    minkowski_sum,
    pontryagin_difference,
    preimage_robust,
    project,
    remove_redundancy,
    split_by_halfspace,
    support,
    vertices,
    with_vertices,
)
from stmpc.geometry.polytope import HPolytope

__all__ = [
    "HPolytope",
    "LPResult",
    "affine_map",
    "bounding_box",
    "box_bounds",
    "chebyshev_ball",
    "clip",
    "contains_point",
    "difference",
    "from_vertices",
    "has_interior",
    "intersection",
    "is_covered",
    "is_empty",
    "is_subset",
    "maximize_many",
    "minkowski_sum",
    "pontryagin_difference",
    "preimage_robust",
    "project",
    "remove_redundancy",
    "solve_lp",
    "split_by_halfspace",
    "support",
    "union_difference",
    "vertices",
    "with_vertices",
]
