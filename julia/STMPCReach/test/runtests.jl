# Hand-worked cases for STMPCReach on its own: `julia --project=julia/STMPCReach -e
# 'using Pkg; Pkg.test()'` from the repository root.

using LinearAlgebra: I
using STMPCReach
using Test

# `{x : lower ≤ x ≤ upper}` as `(A, b)`.
function box(lower::Vector{Float64}, upper::Vector{Float64})
    n = length(lower)
    return (vcat(Matrix(1.0I(n)), -Matrix(1.0I(n))), vcat(upper, -lower))
end

inside(P, x) = contains_hrep(P[1], P[2], x, 1.0e-9)

# Row-stacked `(A_all, b_all, counts)` of a list of `(A, b)`.
stacked(polys...) = (
    reduce(vcat, [p[1] for p in polys]),
    reduce(vcat, [p[2] for p in polys]),
    [length(p[2]) for p in polys],
)

# `(A, b)` with the rows `rows` (a matrix) and offsets `offsets` appended.
with_rows(P, rows, offsets) = (vcat(P[1], rows), vcat(P[2], offsets))

# Whether two H-representations describe the same bounded set, by their support values in
# the rows of both (an LP each, through the package's own `is_covered_hrep` on one member).
same_set(P, Q) =
    is_covered_hrep(P..., Q..., [length(Q[2])], 1.0e-7) &&
    is_covered_hrep(Q..., P..., [length(P[2])], 1.0e-7)

@testset "STMPCReach" begin
    @testset "chebyshev radius" begin
        A, b = box([0.0, 0.0], [2.0, 1.0])
        @test chebyshev_radius_hrep(A, b, 10.0) ≈ 0.5 atol = 1.0e-9
        # capped for large sets
        @test chebyshev_radius_hrep(box([0.0, 0.0], [10.0, 10.0])..., 1.0) ≈
            1.0 atol = 1.0e-9
        # a segment has radius 0, an empty box is reported as -1
        @test chebyshev_radius_hrep(box([0.0, 1.0], [2.0, 1.0])..., 1.0) ≈ 0.0 atol = 1.0e-9
        @test chebyshev_radius_hrep(box([0.0, 1.0], [2.0, 0.0])..., 1.0) == -1.0
        # a zero row with a negative offset is empty whatever the other rows say
        @test chebyshev_radius_hrep([0.0 0.0; 1.0 0.0], [-1.0, 5.0], 1.0) == -1.0
    end

    @testset "has_interior and is_empty" begin
        @test has_interior_hrep(box([0.0, 0.0], [1.0, 1.0])..., 1.0e-9)
        @test !has_interior_hrep(box([0.0, 0.5], [1.0, 0.5])..., 1.0e-9) # measure zero
        @test !has_interior_hrep(box([0.0, 1.0], [1.0, 0.0])..., 1.0e-9) # empty
        @test has_interior_hrep(zeros(0, 2), zeros(0), 1.0e-9)           # whole plane
        @test has_interior_hrep([1.0 0.0], [0.0], 1.0e-9)                # half-plane
        @test is_empty_hrep(box([0.0, 1.0], [1.0, 0.0])...)
        @test !is_empty_hrep(box([0.0, 0.5], [1.0, 0.5])...) # a segment is not empty
        @test !is_empty_hrep(zeros(0, 2), zeros(0))
    end

    @testset "contains and intersection" begin
        P = box([0.0, 0.0], [1.0, 1.0])
        @test inside(P, [1.0, 0.5])
        @test contains_hrep(P..., [1.0 + 1.0e-8, 0.5], 1.0e-7)
        @test !contains_hrep(P..., [1.0 + 1.0e-6, 0.5], 1.0e-7)
        Q = box([0.5, -1.0], [2.0, 2.0])
        A, b = intersection_hrep(P..., Q...)
        @test size(A) == (8, 2) && length(b) == 8
        @test chebyshev_radius_hrep(A, b, 10.0) ≈ 0.25 atol = 1.0e-9
        @test inside((A, b), [0.75, 0.9]) && !inside((A, b), [0.25, 0.5])
    end

    @testset "step: A P ⊕ {Bu} ⊕ W" begin
        W = box([-0.1, -0.1], [0.1, 0.1])
        # identity dynamics: a box shifted by Bu and grown by 0.1
        P = box([0.0, 0.0], [1.0, 1.0])
        S = step_hrep(P..., Matrix(1.0I(2)), [1.0, 0.0], W...)
        @test inside(S, [0.9, -0.1]) && inside(S, [2.1, 1.1])
        @test !inside(S, [0.89, 0.5]) && !inside(S, [2.11, 0.5]) && !inside(S, [1.5, 1.11])
        @test chebyshev_radius_hrep(S..., 10.0) ≈ 0.6 atol = 1.0e-7
        # the drone: A = [1 0.5; 0 1], u = 1, B = [0.5, 1]; every image vertex A v + B u ± w is
        # in the prediction and a point just outside an image edge is not
        A = [1.0 0.5; 0.0 1.0]
        Bu = [0.5, 1.0]
        S = step_hrep(P..., A, Bu, W...)
        for v in ([0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0])
            for w in ([-0.1, -0.1], [0.1, -0.1], [-0.1, 0.1], [0.1, 0.1])
                @test inside(S, A * v + Bu + w)
            end
        end
        # the image of the edge x2 = 1 of P lies on y2 = 2 before adding W: y2 ≤ 2.1 exactly
        @test !inside(S, [1.5, 2.11])
        @test inside(S, [1.5, 2.09])
        # an empty piece stays empty
        @test is_empty_hrep(step_hrep(box([0.0, 1.0], [1.0, 0.0])..., A, Bu, W...)...)
    end

    @testset "split into update cells" begin
        P = box([0.0, 0.0], [1.0, 1.0])
        cells_A = [1.0 0.0; -1.0 0.0; 1.0 0.0] # x1 ≤ 0.5 | x1 ≥ 0.5 | x1 ≤ 0
        cells_b = [0.5, -0.5, 0.0]
        A, b, sizes, kept = split_hrep(P..., cells_A, cells_b, [1, 1, 1], 1.0e-9)
        @test kept == [true, true, false] # x1 ≤ 0 meets P in a segment only
        @test sizes == [5, 5, 0]
        @test size(A) == (10, 2) && length(b) == 10
        @test chebyshev_radius_hrep(A[1:5, :], b[1:5], 10.0) ≈ 0.25 atol = 1.0e-9
        # a cell with no rows (the whole space) keeps the piece
        A, b, sizes, kept = split_hrep(P..., zeros(0, 2), zeros(0), [0], 1.0e-9)
        @test kept == [true] && sizes == [4]
        @test_throws ArgumentError split_hrep(P..., cells_A, cells_b, [1, 1], 1.0e-9)
    end

    @testset "cover" begin
        P = box([0.0, 0.0], [2.0, 2.0])
        left = box([0.0, 0.0], [1.0, 2.0])
        right = box([1.0, 0.0], [2.0, 2.0])
        @test is_covered_hrep(P..., stacked(left, right)..., 1.0e-9)
        @test is_covered_hrep(P..., stacked(right, left)..., 1.0e-9)
        # three overlapping members, none of which contains P
        a = box([0.0, 0.0], [1.2, 2.0])
        c = box([0.8, 0.0], [2.0, 1.1])
        d = box([0.8, 0.9], [2.0, 2.0])
        @test is_covered_hrep(P..., stacked(a, c, d)..., 1.0e-9)
        @test is_covered_hrep(P..., stacked(d, c, a)..., 1.0e-9)
        # a sliver gap of width 1e-3 between the members: not covered
        gap = box([1.001, 0.0], [2.0, 2.0])
        @test !is_covered_hrep(P..., stacked(left, gap)..., 1.0e-9)
        # sticking out of the only member by a sliver of positive measure: not covered
        @test !is_covered_hrep(P..., stacked(box([0.0, 0.0], [2.0, 1.999]))..., 1.0e-9)
        @test !is_covered_hrep(P..., zeros(0, 2), zeros(0), Int[], 1.0e-9)
        # a member that is the whole space covers everything
        @test is_covered_hrep(P..., zeros(0, 2), zeros(0), [0], 1.0e-9)
        # lower-dimensional pieces have no measure to discard: a point is covered iff some
        # member contains it; a segment when one member contains all of it
        @test is_covered_hrep(
            box([0.5, 0.5], [0.5, 0.5])...,
            stacked(right, left)...,
            1.0e-9,
        )
        @test !is_covered_hrep(
            box([3.0, 0.5], [3.0, 0.5])...,
            stacked(left, right)...,
            1.0e-9,
        )
        @test !is_covered_hrep(box([3.0, 0.0], [3.0, 1.0])..., stacked(left)..., 1.0e-9)
        @test is_covered_hrep(
            box([0.2, 1.0], [0.8, 1.0])...,
            stacked(right, left)...,
            1.0e-9,
        )
        # A segment covered only jointly by two members IS covered; the test answers `false`
        # (the known conservative answer for lower-dimensional pieces, docs/julia.md), which is
        # the sound side but not the wanted one: `@test_broken` records it and fails as an
        # "unexpected pass" once the answer becomes right.
        @test_broken is_covered_hrep(
            box([0.5, 1.0], [1.5, 1.0])...,
            stacked(left, right)...,
            1.0e-9,
        )
        # an empty piece is covered
        @test is_covered_hrep(
            box([0.0, 1.0], [1.0, 0.0])...,
            zeros(0, 2),
            zeros(0),
            Int[],
            1.0e-9,
        )
    end

    @testset "zero rows" begin
        P = box([0.0, 0.0], [1.0, 1.0])
        trivial = with_rows(P, zeros(1, 2), [0.5])      # 0·x ≤ 0.5: every x
        impossible = with_rows(P, zeros(1, 2), [-0.5])  # 0·x ≤ -0.5: no x
        W = box([-0.1, -0.1], [0.1, 0.1])
        A = [1.0 0.5; 0.0 1.0]
        Bu = [0.5, 1.0]
        # emptiness and interior
        @test !is_empty_hrep(trivial...) && is_empty_hrep(impossible...)
        @test !is_empty_hrep(zeros(1, 2), [0.0])      # only trivial rows: the whole plane
        @test is_empty_hrep(zeros(1, 2), [-1.0e-12])
        @test has_interior_hrep(trivial..., 1.0e-9) && !has_interior_hrep(impossible..., 1.0e-9)
        # step: a trivial row changes nothing, an impossible row in P or in W gives ∅
        S = step_hrep(trivial..., A, Bu, W...)
        @test same_set(S, step_hrep(P..., A, Bu, W...))
        @test all(!iszero(S[1][i, :]) for i in axes(S[1], 1))
        @test is_empty_hrep(step_hrep(impossible..., A, Bu, W...)...)
        @test is_empty_hrep(step_hrep(P..., A, Bu, with_rows(W, zeros(1, 2), [-1.0])...)...)
        @test same_set(step_hrep(P..., A, Bu, with_rows(W, zeros(1, 2), [1.0])...),
                       step_hrep(P..., A, Bu, W...))
        # split: the parts carry no zero row; an impossible row keeps nothing
        cells_A = [1.0 0.0; -1.0 0.0]
        cells_b = [0.5, -0.5]
        A_parts, _, sizes, kept = split_hrep(trivial..., cells_A, cells_b, [1, 1], 1.0e-9)
        @test kept == [true, true] && sizes == [5, 5]
        @test all(!iszero(A_parts[i, :]) for i in axes(A_parts, 1))
        _, _, sizes, kept = split_hrep(impossible..., cells_A, cells_b, [1, 1], 1.0e-9)
        @test kept == [false, false] && sizes == [0, 0]
        # a zero row in a cell: trivial keeps the part, impossible drops it
        _, _, _, kept = split_hrep(P..., [1.0 0.0; 0.0 0.0; 0.0 0.0], [0.5, 1.0, -1.0],
                                   [2, 1], 1.0e-9)
        @test kept == [true, false]
        # cover: an impossible P is covered by nothing; an impossible member covers nothing; a
        # trivial row changes nothing, in P or in a member, full- or lower-dimensional
        left = box([0.0, 0.0], [0.5, 1.0])
        right = box([0.5, 0.0], [1.0, 1.0])
        @test is_covered_hrep(impossible..., zeros(0, 2), zeros(0), Int[], 1.0e-9)
        @test is_covered_hrep(trivial..., stacked(left, right)..., 1.0e-9)
        @test !is_covered_hrep(P..., stacked(with_rows(P, zeros(1, 2), [-1.0]))..., 1.0e-9)
        @test is_covered_hrep(P..., stacked(with_rows(P, zeros(1, 2), [1.0]))..., 1.0e-9)
        point = with_rows(box([0.25, 0.5], [0.25, 0.5]), zeros(1, 2), [2.0])
        @test is_covered_hrep(point..., stacked(with_rows(left, zeros(1, 2), [0.0]))..., 1.0e-9)
        @test !is_covered_hrep(point..., stacked(with_rows(left, zeros(1, 2), [-1.0]))...,
                               1.0e-9)
        @test !is_covered_hrep(point..., stacked(right)..., 1.0e-9)
    end

    @testset "singular A: elimination, not inversion" begin
        P = box([0.0, 0.0], [1.0, 1.0])
        W = box([-0.1, -0.1], [0.1, 0.1])
        Bu = [0.5, 1.0]
        # rank 1: A P = {(s, 0) : 0 ≤ s ≤ 2}, so A P ⊕ {Bu} ⊕ W = [0.4, 2.6] × [0.9, 1.1]
        S = step_hrep(P..., [1.0 1.0; 0.0 0.0], Bu, W...)
        @test same_set(S, box([0.4, 0.9], [2.6, 1.1]))
        @test inside(S, [0.4, 0.9]) && inside(S, [2.6, 1.1])
        @test !inside(S, [1.5, 1.11]) && !inside(S, [2.61, 1.0])
        # rank 1, not axis-aligned: A P is the segment from (0, 0) to (3, 6) on y₂ = 2 y₁
        S = step_hrep(P..., [1.0 2.0; 2.0 4.0], zeros(2), W...)
        for t in (0.0, 0.5, 1.0)
            @test inside(S, [3t, 6t])
        end
        # along the segment's unit normal n = (2, -1)/√5, W reaches h_W(n) = 0.3/√5 ≈ 0.134:
        # S is a strip of that half-width around the middle of the segment
        @test !inside(S, [1.5 + 0.25, 3.0 - 0.25]) # n·(0.25, -0.25) = 0.75/√5 ≈ 0.335
        @test inside(S, [1.5 + 0.05, 3.0 - 0.05])  # 0.15/√5 ≈ 0.067
        @test chebyshev_radius_hrep(S..., 10.0) ≈ 0.3 / sqrt(5.0) atol = 1.0e-7
        # rank 0: everything maps to Bu
        S = step_hrep(P..., zeros(2, 2), Bu, W...)
        @test same_set(S, box(Bu .- 0.1, Bu .+ 0.1))
    end

    @testset "redundant rows are removed after the sum" begin
        # a box grown by a box is a box: the projection's extra rows are all redundant
        S = step_hrep(box([0.0, 0.0], [1.0, 1.0])..., Matrix(1.0I(2)), zeros(2),
                      box([-0.1, -0.1], [0.1, 0.1])...)
        @test size(S[1], 1) == 4
        @test same_set(S, box([-0.1, -0.1], [1.1, 1.1]))
    end

    @testset "unbounded sets: half-plane members and the ρ = Inf path" begin
        P = box([0.0, 0.0], [2.0, 2.0])
        lower = ([1.0 0.0], [1.0])   # x₁ ≤ 1
        upper = ([-1.0 0.0], [-1.0]) # x₁ ≥ 1
        @test is_covered_hrep(P..., stacked(lower, upper)..., 1.0e-9)
        @test !is_covered_hrep(P..., stacked(lower)..., 1.0e-9)
        # a segment in a half-plane: finite support values
        segment = box([0.0, 1.0], [0.5, 1.0])
        @test is_covered_hrep(segment..., stacked(lower)..., 1.0e-9)
        @test !is_covered_hrep(segment..., stacked(upper)..., 1.0e-9)
        # the line x₂ = 0 has no interior and is unbounded in ±x₁: ρ(±e₁) = Inf
        line = ([0.0 1.0; 0.0 -1.0], [0.0, 0.0])
        @test !has_interior_hrep(line..., 1.0e-9) && !is_empty_hrep(line...)
        @test is_covered_hrep(line..., stacked(([0.0 1.0], [0.5]))..., 1.0e-9) # ρ(e₂) = 0
        @test !is_covered_hrep(line..., stacked(lower)..., 1.0e-9)              # ρ(e₁) = Inf
        @test !is_covered_hrep(line..., stacked(box([-9.0, -1.0], [9.0, 1.0]))..., 1.0e-9)
        @test is_covered_hrep(line..., zeros(0, 2), zeros(0), [0], 1.0e-9)     # whole plane
        # the interior test stays bounded (radius capped) on a half-plane and a strip
        @test has_interior_hrep(lower..., 1.0e-9)
        @test chebyshev_radius_hrep([0.0 1.0; 0.0 -1.0], [1.0, 1.0], 10.0) ≈ 1.0 atol = 1.0e-9
    end

    @testset "PyArray-like inputs: views, transposes, other element types" begin
        # juliacall passes NumPy arrays as strided `PyArray`s; every function copies its
        # inputs to `Matrix{Float64}`/`Vector{Float64}`, so any `AbstractArray` must do
        P = box([0.0, 0.0], [1.0, 1.0])
        W = box([-0.1, -0.1], [0.1, 0.1])
        A = [1.0 0.5; 0.0 1.0]
        Bu = [0.5, 1.0]
        wide = hcat(P[1], ones(4))               # P's rows in a wider array
        P_view = (view(wide, :, 1:2), view(vcat(P[2], 9.0), 1:4))
        A_t = transpose(collect(transpose(A)))  # a lazy transpose, as a row-major array reads
        reference = step_hrep(P..., A, Bu, W...)
        @test same_set(step_hrep(P_view..., A_t, view(Bu, :), W...), reference)
        @test same_set(step_hrep(Float32.(P[1]), Float32.(P[2]), A, Bu, W...), reference)
        @test same_set(step_hrep(Int.(P[1]), Int.(P[2]), A_t, Bu, W...), reference)
        @test has_interior_hrep(P_view..., 1.0e-9) && !is_empty_hrep(P_view...)
        @test contains_hrep(P_view..., view([0.5, 0.5, 7.0], 1:2), 1.0e-9)
        cells_A = [1.0 0.0; -1.0 0.0]
        _, _, sizes, kept = split_hrep(P_view..., transpose(collect(transpose(cells_A))),
                                       [0.5, -0.5], Int32[1, 1], 1.0e-9)
        @test kept == [true, true] && sizes == [5, 5]
        members = stacked(box([0.0, 0.0], [0.5, 1.0]), box([0.5, 0.0], [1.0, 1.0]))
        @test is_covered_hrep(P_view..., transpose(collect(transpose(members[1]))),
                              view(members[2], :), Int32.(members[3]), 1.0e-9)
        @test chebyshev_radius_hrep(P_view..., 10.0) ≈ 0.5 atol = 1.0e-9
    end
end
