"""
    STMPCReach

The set operations of stmpc's Julia backend (DESIGN.md §5), on LazySets.jl.

Every exported function takes plain arrays and returns plain arrays or `Bool`s, so that the
Python adapter `stmpc.reach.julia_backend` can call it through juliacall. An H-polytope is a
pair `(A, b)` for `{x ∈ ℝⁿ : A x ≤ b}` with `A` of size `(m, n)` and `b` of length `m`; a list
of polytopes is passed row-stacked, `A_all = [A_1; A_2; …]`, `b_all = [b_1; b_2; …]`, with
`counts[k]` the number of rows of polytope `k`.

Soundness (DESIGN.md §3): predictions are exact (an outer approximation); on doubt
`is_covered_hrep` answers `false` ("not safe") and `has_interior_hrep` answers `true`
("overlap"), so a numerical failure can only shorten a trigger interval. Zero rows `0·x ≤ c`
are accepted everywhere: dropped when `c ≥ 0`, the empty set when `c < 0` (`_nonzero_rows`).
Every LP decided on here is solved by HiGHS (`_lp_solver`), LazySets' `isempty` and `ρ`
included (solver.jl lists what stays outside).

Written against LazySets 3 to 7 (checked against the source of 5.3, 6.0, 6.1 and 7.0); it has
never been run in this project, which cannot install Julia (docs/julia.md).
"""
module STMPCReach

using LinearAlgebra: norm
using LazySets:
    HPolyhedron,
    HPolytope,
    constraints_list,
    linear_map,
    minkowski_sum,
    tosimplehrep,
    translate,
    ρ
# Loaded for LazySets, not called here. Its concrete Minkowski sum of two `HPolytope`s projects
# a lifted polyhedron with Polyhedra.jl and CDDLib (`_minkowski_sum_hrep_preprocess`), and its
# linear map of an `HPolytope` by a singular (or badly conditioned) square matrix eliminates
# variables the same way (`LinearMapElimination`: Polyhedra's `eliminate` with CDDLib's block
# elimination), not through vertices. How LazySets picks the two up differs by version: up to
# 6.x through Requires (`@require Polyhedra` / `@require CDDLib` hooks in its `__init__`), from
# 7.0 through package extensions (`LazySetsPolyhedraExt`, loaded with JuMP, GLPK and Polyhedra,
# and `LazySetsCDDLibExt`, which supplies `default_cddlib_backend`). Importing both here makes
# either mechanism fire.
# fatou-ignore unused-import
import CDDLib
# fatou-ignore unused-import
import Polyhedra

import HiGHS
import JuMP

const MOI = JuMP.MOI

export chebyshev_radius_hrep,
    contains_hrep,
    has_interior_hrep,
    intersection_hrep,
    is_covered_hrep,
    is_empty_hrep,
    split_hrep,
    step_hrep

include("arrays.jl")
include("solver.jl")
include("interior.jl")
include("operations.jl")
include("cover.jl")

end # module
