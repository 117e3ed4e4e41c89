# The one LP solver of the package.
#
# Every linear programme STMPCReach decides on is solved by HiGHS: its own LPs (the Chebyshev
# radius, the redundancy removal below) and LazySets' (`isempty`, `ρ`), which get it through
# their `solver` keyword. LazySets' own default is GLPK; two solvers could disagree on a
# borderline case (a set that is empty by 1e-10, a support value on a facet), and one solver,
# passed explicitly, cannot. What stays outside: CDDLib's elimination inside LazySets'
# `minkowski_sum` and singular `linear_map` (no LP), and the duplicate removal Polyhedra runs
# after a singular `linear_map`, which takes no solver argument.

"""
    _lp_solver()

The optimizer factory for every LP: HiGHS, silent. Accepted wherever JuMP takes an optimizer
(`JuMP.Model(_lp_solver())`) and by LazySets' `solver` keyword (its `linprog` builds
`JuMP.Model(solver)` from it).
"""
_lp_solver() = JuMP.optimizer_with_attributes(HiGHS.Optimizer, MOI.Silent() => true)

"""
    _remove_redundant(A, b) -> (A′, b′)

`{x : A x ≤ b}` without redundant rows: row `j` is dropped when `max aⱼᵀx` over the rows kept
so far and the rows not yet examined, with row `j` itself relaxed to `aⱼᵀx ≤ bⱼ + 1`, is at
most `bⱼ + 1e-9 max(1, |bⱼ|)` (the relaxation keeps the LP bounded when the set is). This is
LazySets' `remove_redundant_constraints!` algorithm, on HiGHS. A row is kept whenever its LP
does not end `OPTIMAL` (unbounded, or a solver failure), so the result is never smaller than
the input set and larger only by the tolerance.
"""
function _remove_redundant(A::Matrix{Float64}, b::Vector{Float64})
    m, n = size(A)
    kept = collect(1:m)
    for j in 1:m
        others = filter(i -> i != j, kept)
        model = JuMP.Model(_lp_solver())
        JuMP.@variable(model, x[1:n])
        for i in others
            JuMP.@constraint(model, sum(A[i, k] * x[k] for k in 1:n) <= b[i])
        end
        JuMP.@constraint(model, sum(A[j, k] * x[k] for k in 1:n) <= b[j] + 1.0)
        JuMP.@objective(model, Max, sum(A[j, k] * x[k] for k in 1:n))
        JuMP.optimize!(model)
        if JuMP.termination_status(model) == MOI.OPTIMAL &&
           JuMP.objective_value(model) <= b[j] + 1.0e-9 * max(1.0, abs(b[j]))
            kept = others
        end
    end
    return (A[kept, :], b[kept])
end
