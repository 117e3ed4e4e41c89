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
        stacked(polys...) = (
            reduce(vcat, [p[1] for p in polys]),
            reduce(vcat, [p[2] for p in polys]),
            [length(p[2]) for p in polys],
        )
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
        # (conservative) a segment covered only jointly by two members
        @test !is_covered_hrep(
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
end
