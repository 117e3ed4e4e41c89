"""
    is_covered_hrep(A_P, b_P, A_members, b_members, counts, tol) -> Bool

Exact cover test `P ⊆ S_1 ∪ … ∪ S_J` up to measure zero (safety, DESIGN.md §3.1), for
`P = {x : A_P x ≤ b_P}` and members `S_j = {x : C_j x ≤ d_j}` row-stacked in `A_members`,
`b_members` (`counts[j]` rows each).

### Algorithm

Region difference, the same recursion as the Python backend's cover test: a remainder `R`
without interior is covered; otherwise, with `S_j = {c_kᵀ x ≤ d_k, k = 1, …, K}`,

    R ∖ S_j = ⋃_k  R ∩ {c_iᵀ x ≤ d_i, i < k} ∩ {c_kᵀ x ≥ d_k}

and each of these (disjoint up to boundaries) parts must be covered by `S_{j+1}, …, S_J`.
A member whose intersection with `R` has no interior is skipped. Interior is decided by
`has_interior_hrep`, which answers `true` on a solver failure, so a failure can only make a
part "uncovered": the test never answers `true` for a set that is not covered.

A nonempty `P` without interior (lower-dimensional, e.g. a single state) has no measure to
discard: it is declared covered only when one member contains all of it (LazySets' support
function `ρ(c, P) ≤ d + tol‖c‖` for every row of the member, on HiGHS). That is exact for a
point and conservative (may answer `false`) for a segment covered jointly by several members
(the Python backend works in the piece's affine hull and says `true` there).

Zero rows (`_nonzero_rows`): a row `0·x ≤ c` with `c ≥ 0` is dropped, one with `c < 0` makes its
set empty — an empty `P` is covered, an empty member covers nothing and is left out. A failing
emptiness LP reads "not empty" and a failing support-function LP "not contained", so neither
can make the answer `true`.
"""
function is_covered_hrep(
    A_P::AbstractMatrix,
    b_P::AbstractVector,
    A_members::AbstractMatrix,
    b_members::AbstractVector,
    counts::AbstractVector,
    tol::Real,
)
    A, b, P_empty = _nonzero_rows(_matrix(A_P), _vector(b_P))
    if P_empty
        return true
    end
    members = Tuple{Matrix{Float64}, Vector{Float64}}[]
    for (C, d) in _blocks(A_members, b_members, counts)
        C, d, member_empty = _nonzero_rows(C, d)
        member_empty || push!(members, (C, d))
    end
    if !has_interior_hrep(A, b, tol)
        if _is_empty_or_false(A, b)
            return true
        end
        return any(member -> _contains_set(A, b, member, tol), members)
    end
    return _covered(A, b, members, 1, tol)
end

# `is_empty_hrep`, reading a failing LP as "not empty" (the answer that cannot make a cover
# test say `true`: the containment test that follows decides).
function _is_empty_or_false(A::Matrix{Float64}, b::Vector{Float64})
    try
        return is_empty_hrep(A, b)
    catch err
        err isa MethodError && rethrow()
        return false
    end
end

# Whether `{x : A x ≤ b} ⊆ {x : C x ≤ d}` for a nonempty `P = {x : A x ≤ b}`, both without
# zero rows: `ρ(c_k, P) ≤ d_k + tol ‖c_k‖` for every row, with LazySets' support function of an
# `HPolyhedron` on HiGHS (an LP; `Inf` where `P` is unbounded in direction `c_k`). A member
# without rows (the whole space) contains everything; a `P` without rows (the whole space) is
# contained only in such a member. Building `P` and every solver failure answer `false` (not
# contained); a `MethodError` is a programming error and propagates.
function _contains_set(
    A::Matrix{Float64},
    b::Vector{Float64},
    member::Tuple{Matrix{Float64}, Vector{Float64}},
    tol::Real,
)
    C, d = member
    if size(C, 1) == 0
        return true
    end
    if size(A, 1) == 0
        return false
    end
    solver = _lp_solver()
    try
        P = HPolyhedron(A, b)
        for k in axes(C, 1)
            c = C[k, :]
            if !(ρ(c, P; solver = solver) <= d[k] + tol * norm(c))
                return false
            end
        end
    catch err
        err isa MethodError && rethrow()
        return false
    end
    return true
end

# Whether `{x : A x ≤ b}` is covered by `members[j:end]` up to measure zero.
function _covered(
    A::Matrix{Float64},
    b::Vector{Float64},
    members::Vector{Tuple{Matrix{Float64}, Vector{Float64}}},
    j::Int,
    tol::Real,
)
    if !has_interior_hrep(A, b, tol)
        return true
    end
    if j > length(members)
        return false
    end
    C, d = members[j]
    if !has_interior_hrep(vcat(A, C), vcat(b, d), tol)
        return _covered(A, b, members, j + 1, tol)
    end
    A_rest, b_rest = A, b
    for k in axes(C, 1)
        outside_A = vcat(A_rest, -C[k:k, :])
        outside_b = vcat(b_rest, -d[k])
        if !_covered(outside_A, outside_b, members, j + 1, tol)
            return false
        end
        A_rest = vcat(A_rest, C[k:k, :])
        b_rest = vcat(b_rest, d[k])
    end
    return true
end
