"""
    chebyshev_radius_hrep(A, b, cap=1.0)

The radius of the largest Euclidean ball inside `P = {x : A x ≤ b}`, capped at `cap`: the
optimal `r` of the linear programme

    max r   s.t.   a_iᵀ x + ‖a_i‖₂ r ≤ b_i  (i = 1, …, m),   0 ≤ r ≤ cap

in the variables `(x, r) ∈ ℝⁿ × ℝ`, solved by HiGHS through JuMP (`_lp_solver`, the solver of
every LP here). Zero rows are dropped first (`_nonzero_rows`). Returns `-1.0` when `P` is empty
(the LP is infeasible, or a row `0·x ≤ b_i` has `b_i < 0`) and `NaN` when the solver ends with
any other status. The cap keeps the LP bounded for unbounded `P` (an update cell may
be a half-space); `P` is lower-dimensional (measure zero) exactly when the radius is `0`.

LazySets' `chebyshev_center_radius` goes through `Polyhedra.chebyshevcenter`, which throws for
empty sets; this LP answers for every input, which is what an emptiness-tolerant interior test
needs.
"""
function chebyshev_radius_hrep(A::AbstractMatrix, b::AbstractVector, cap::Real = 1.0)
    A, b, infeasible = _nonzero_rows(_matrix(A), _vector(b))
    if infeasible
        return -1.0
    end
    m, n = size(A)
    model = JuMP.Model(_lp_solver())
    JuMP.@variable(model, x[1:n])
    JuMP.@variable(model, 0.0 <= r <= Float64(cap))
    for i in 1:m
        norm_i = norm(view(A, i, :))
        JuMP.@constraint(model, sum(A[i, j] * x[j] for j in 1:n) + norm_i * r <= b[i])
    end
    JuMP.@objective(model, Max, r)
    JuMP.optimize!(model)
    status = JuMP.termination_status(model)
    if status == MOI.OPTIMAL
        return Float64(JuMP.value(r))
    elseif status == MOI.INFEASIBLE || status == MOI.INFEASIBLE_OR_UNBOUNDED
        # `r` is bounded and the objective does not involve `x`: the LP cannot be unbounded.
        return -1.0
    end
    return NaN
end

"""
    has_interior_hrep(A, b, tol) -> Bool

Whether `{x : A x ≤ b}` has a nonempty interior: Chebyshev radius `> tol` (the Python backend's
rule). Lower-dimensional sets (e.g. the shared facet of two update cells) and empty sets answer
`false`; a solver failure answers `true` (DESIGN.md §3: on doubt, "overlap").
"""
function has_interior_hrep(A::AbstractMatrix, b::AbstractVector, tol::Real)
    radius = chebyshev_radius_hrep(A, b, max(1.0, 2 * tol))
    return isnan(radius) || radius > tol
end
