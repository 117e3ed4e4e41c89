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
("overlap"), so a numerical failure can only shorten a trigger interval.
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
# Loaded for LazySets, not called here: its concrete Minkowski sum of two `HPolytope`s
# projects a lifted polyhedron with Polyhedra.jl and CDDLib (`_minkowski_sum_hrep_preprocess`
# requires both, and CDDLib supplies the default backend through LazySets' CDDLib extension),
# and its linear map of an `HPolytope` by a singular matrix goes through Polyhedra's vertices.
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
include("interior.jl")
include("operations.jl")
include("cover.jl")

end # module
