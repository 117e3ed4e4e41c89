"""
    step_hrep(A_P, b_P, A, Bu, A_W, b_W) -> (A′, b′)

One-step prediction of a piece (paper Def. 3): the H-representation of the exact set
`A P ⊕ {B u} ⊕ W` for `P = {x : A_P x ≤ b_P}` and `W = {w : A_W w ≤ b_W}` (both bounded),
`A` of size `(n, n)` and `Bu = B u` of length `n`. Zero rows are dropped (`_nonzero_rows`);
an empty `P` or `W` (a zero row with a negative offset, or an infeasible LP) maps to the empty
set, written `x₁ ≤ -1, -x₁ ≤ -1`; a `W` without rows (the whole space) gives the whole space.
A `P` without rows is the whole space, not a bounded piece: an `ArgumentError`.

### Algorithm

LazySets, on `HPolytope`s:
- `linear_map(A, P)`: `{y : A_P A⁻¹ y ≤ b_P}` when `A` passes LazySets' invertibility check (a
  bound on its condition number); otherwise (a singular or badly conditioned `A`; `A` is
  square, so LazySets' "lift" does not apply) elimination of `x` from
  `{(y, x) : y = A x, A_P x ≤ b_P}` by Polyhedra with CDDLib's block elimination — the same
  choice in LazySets 3 to 7;
- `translate(AP, Bu)`: shifts every offset, `b ↦ b + A′ Bu`;
- `minkowski_sum(P, Q; prune=false)` for two `HPolytope`s: projection of the lifted polyhedron
  `{(x, y) : A_P y ≤ b_P, A_W (x − y) ≤ b_W}` onto `x` (Polyhedra/CDDLib, Fourier–Motzkin),
  then redundant rows removed by `_remove_redundant` on HiGHS (LazySets' `prune=true` would
  run the same algorithm on its default solver, GLPK).

Emptiness of `P` and `W` is LazySets' `isempty` with the solver `_lp_solver()` (HiGHS).
"""
function step_hrep(
    A_P::AbstractMatrix,
    b_P::AbstractVector,
    A::AbstractMatrix,
    Bu::AbstractVector,
    A_W::AbstractMatrix,
    b_W::AbstractVector,
)
    n = size(A_P, 2)
    C, d, P_infeasible = _nonzero_rows(_matrix(A_P), _vector(b_P))
    E, f, W_infeasible = _nonzero_rows(_matrix(A_W), _vector(b_W))
    if P_infeasible || W_infeasible
        return _empty_hrep(n)
    end
    size(C, 1) > 0 ||
        throw(ArgumentError("step_hrep needs a bounded piece P; it has no non-zero row"))
    P = HPolytope(C, d)
    if isempty(P; solver = _lp_solver())
        return _empty_hrep(n)
    end
    if size(E, 1) == 0
        return (zeros(0, n), zeros(0))
    end
    W = HPolytope(E, f)
    if isempty(W; solver = _lp_solver())
        return _empty_hrep(n)
    end
    mapped = HPolytope(constraints_list(linear_map(_matrix(A), P)))
    shifted = translate(mapped, _vector(Bu))
    summed, s, _ = _nonzero_rows(_hrep(minkowski_sum(shifted, W; prune = false), n)...)
    return _remove_redundant(summed, s)
end

"""
    split_hrep(A_P, b_P, A_cells, b_cells, counts, tol) -> (A_parts, b_parts, sizes, kept)

`P ∩ C_k` for every update cell `C_k` (row-stacked in `A_cells`, `b_cells` with `counts[k]`
rows each; a cell with no rows is the whole space). `kept[k]` says whether `P ∩ C_k` has a
nonempty interior (`has_interior_hrep` with `tol`); the kept parts are returned row-stacked in
`A_parts`, `b_parts`, part `k` having `sizes[k]` rows (`0` when dropped); rows `0·x ≤ c` with
`c ≥ 0` are left out of the parts (a zero row with `c < 0` makes the part empty, so it is
dropped). Dropping the measure-zero intersections loses no state that can be told apart: cells share their
boundaries, and every boundary point belongs to a full-dimensional neighbour (DESIGN.md §3.2).
"""
function split_hrep(
    A_P::AbstractMatrix,
    b_P::AbstractVector,
    A_cells::AbstractMatrix,
    b_cells::AbstractVector,
    counts::AbstractVector,
    tol::Real,
)
    A, b, P_empty = _nonzero_rows(_matrix(A_P), _vector(b_P))
    n = size(A, 2)
    parts_A = Matrix{Float64}[]
    parts_b = Vector{Float64}[]
    sizes = Int[]
    kept = Bool[]
    for (C, d) in _blocks(A_cells, b_cells, counts)
        A_k = vcat(A, C)
        b_k = vcat(b, d)
        if !P_empty && has_interior_hrep(A_k, b_k, tol)
            A_k, b_k, _ = _nonzero_rows(A_k, b_k)
            push!(parts_A, A_k)
            push!(parts_b, b_k)
            push!(sizes, length(b_k))
            push!(kept, true)
        else
            push!(sizes, 0)
            push!(kept, false)
        end
    end
    A_parts = isempty(parts_A) ? zeros(0, n) : reduce(vcat, parts_A)
    b_parts = isempty(parts_b) ? zeros(0) : reduce(vcat, parts_b)
    return (A_parts, b_parts, sizes, kept)
end

"""
    is_empty_hrep(A, b) -> Bool

Whether `{x : A x ≤ b} = ∅`: `true` when a zero row has a negative offset; otherwise, without
the zero rows, LazySets' `isempty(::HPolyhedron)` (a feasibility LP) on HiGHS. No rows (or only
rows `0·x ≤ c` with `c ≥ 0`) means the whole space: not empty. LazySets throws an
`ArgumentError` when the LP ends with another status; it reaches Python as `SolverError`,
which `SafeBackend` reads as "not empty" (DESIGN.md §3.1).
"""
function is_empty_hrep(A::AbstractMatrix, b::AbstractVector)
    C, d, infeasible = _nonzero_rows(_matrix(A), _vector(b))
    if infeasible
        return true
    end
    if size(C, 1) == 0
        return false
    end
    return isempty(HPolyhedron(C, d); solver = _lp_solver())
end

"""
    intersection_hrep(A_P, b_P, A_Q, b_Q) -> (A, b)

`P ∩ Q` as the stacked inequalities of both: what LazySets' concrete `intersection` of two
`HPolyhedron`s does before it prunes. No redundancy removal and no emptiness LP here: callers
decide emptiness and interior with `is_empty_hrep` / `has_interior_hrep`, so the result is
always an H-representation (never LazySets' `EmptySet`). Zero rows pass through unchanged
(nothing here builds a LazySets set; every function taking the result drops them).
"""
function intersection_hrep(
    A_P::AbstractMatrix,
    b_P::AbstractVector,
    A_Q::AbstractMatrix,
    b_Q::AbstractVector,
)
    return (vcat(_matrix(A_P), _matrix(A_Q)), vcat(_vector(b_P), _vector(b_Q)))
end

"""
    contains_hrep(A, b, x, tol) -> Bool

Whether the point `x` satisfies `A x ≤ b + tol` (observations carry floating-point error).
Written out rather than LazySets' `x ∈ P`, whose `_leq` adds a tolerance relative to the
magnitudes, so that both backends use the same absolute tolerance.
"""
function contains_hrep(A::AbstractMatrix, b::AbstractVector, x::AbstractVector, tol::Real)
    return all(_matrix(A) * _vector(x) .<= _vector(b) .+ tol)
end
