# Arrays at the language boundary.
#
# juliacall hands NumPy arrays over as `PyArray`s (`AbstractArray`s with NumPy's row-major
# strides and element types); every exported function copies its inputs into native `Float64`
# arrays first, which also accepts views, transposes and plain Julia arrays.

_matrix(A::AbstractMatrix) = Matrix{Float64}(A)

_vector(b::AbstractVector) = Vector{Float64}(b)

# How an empty result is written in `n` dimensions: `x₁ ≤ -1` and `-x₁ ≤ -1` (unit rows, no
# zero row; the Python side's `HPolytope.empty`).
function _empty_hrep(n::Integer)
    A = zeros(2, n)
    A[1, 1] = 1.0
    A[2, 1] = -1.0
    return (A, [-1.0, -1.0])
end

"""
    _nonzero_rows(A, b) -> (A′, b′, infeasible)

`{x : A x ≤ b}` without its zero rows. A row `0·x ≤ bᵢ` holds for every `x` when `bᵢ ≥ 0`
(dropped) and for none when `bᵢ < 0`: then `infeasible` is `true` and the set is empty
whatever the other rows say. LazySets cannot hold a zero row (`HalfSpace` asserts a non-zero
normal vector), so every function that builds a LazySets set from `(A, b)` goes through here.
"""
function _nonzero_rows(A::Matrix{Float64}, b::Vector{Float64})
    size(A, 1) == length(b) ||
        throw(ArgumentError("A has $(size(A, 1)) rows but b has $(length(b)) entries"))
    keep = [!iszero(view(A, i, :)) for i in axes(A, 1)]
    infeasible = any(b[.!keep] .< 0.0)
    return (A[keep, :], b[keep], infeasible)
end

# The simple H-representation `(A, b)` of a polyhedral LazySets set in `n` dimensions.
# `tosimplehrep(constraints)` returns a 0×0 matrix for an empty list, hence the explicit case.
function _hrep(X, n::Integer)
    clist = constraints_list(X)
    if isempty(clist)
        return (zeros(0, n), zeros(0))
    end
    A, b = tosimplehrep(clist)
    return (Matrix{Float64}(A), Vector{Float64}(b))
end

# The polytopes `(A_k, b_k)` of a row-stacked list; `counts[k]` rows each.
function _blocks(A_all::AbstractMatrix, b_all::AbstractVector, counts::AbstractVector)
    A = _matrix(A_all)
    b = _vector(b_all)
    size(A, 1) == length(b) ||
        throw(ArgumentError("A has $(size(A, 1)) rows but b has $(length(b)) entries"))
    blocks = Tuple{Matrix{Float64}, Vector{Float64}}[]
    start = 1
    for count in counts
        count >= 0 || throw(ArgumentError("negative row count $count"))
        stop = start + Int(count) - 1
        push!(blocks, (A[start:stop, :], b[start:stop]))
        start = stop + 1
    end
    start == size(A, 1) + 1 ||
        throw(ArgumentError("row counts add up to $(start - 1), not $(size(A, 1))"))
    return blocks
end
