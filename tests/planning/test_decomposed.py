"""Block-separable node QPs (stmpc.planning.decomposed) against the single DAQP workspace."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.planning.daqp_adapter import RowSwitchedQP
from stmpc.planning.decomposed import BlockQP, components, node_qp


def _separable(rng: np.random.Generator, sizes: tuple[int, ...], rows_each: int):
    """A random QP whose variables split into blocks of ``sizes`` (interleaved columns), with
    one extra zero row; returns (H, A, lower, upper, groups)."""
    d = sum(sizes)
    perm = rng.permutation(d)
    groups, start = [], 0
    for k in sizes:
        groups.append(np.sort(perm[start:start + k]))
        start += k
    H = np.zeros((d, d))
    rows = []
    for cols in groups:
        M = rng.normal(size=(len(cols), len(cols)))
        H[np.ix_(cols, cols)] = M @ M.T + np.eye(len(cols))
        for _ in range(rows_each):
            row = np.zeros(d)
            row[cols] = rng.normal(size=len(cols))
            rows.append(row)
    rows.append(np.zeros(d))
    return H, np.array(rows), -np.ones(d), np.ones(d), groups


def test_components_find_the_blocks_and_nothing_more():
    rng = np.random.default_rng(1)
    H, A, _, _, groups = _separable(rng, (3, 2, 4), 5)
    found = components(H, A)
    assert sorted(map(tuple, found)) == sorted(map(tuple, groups))
    A[0, groups[0][0]] = A[0, groups[1][0]] = 1.0  # one row couples blocks 0 and 1
    assert len(components(H, A)) == 2


def test_dense_problem_stays_one_workspace():
    rng = np.random.default_rng(2)
    M = rng.normal(size=(4, 4))
    qp = node_qp(M @ M.T + np.eye(4), rng.normal(size=(3, 4)), -np.ones(4), np.ones(4))
    assert isinstance(qp, RowSwitchedQP)


@pytest.mark.parametrize("seed", range(6))
def test_block_solves_equal_the_joint_solve(seed):
    """Random row switches and bounds: same status, optimum and value as one DAQP workspace,
    warm starts from a parent's working set included; a violated zero row is infeasible."""
    rng = np.random.default_rng(seed)
    H, A, lo, hi, groups = _separable(rng, (2, 3, 3), 6)
    joint = RowSwitchedQP(H, np.zeros(H.shape[0]), A, lo, hi)
    blocks = node_qp(H, A, lo, hi)
    assert isinstance(blocks, BlockQP)
    R = A.shape[0]
    statuses, calls = set(), 0
    for _ in range(40):
        on = rng.random(R) < 0.5
        upper = np.where(on, rng.normal(scale=0.6, size=R), np.inf)
        a, b = joint.solve(upper), blocks.solve(upper)
        calls += 1
        assert a.status == b.status
        statuses.add(a.status)
        if a.status != 1:
            continue
        assert b.value == pytest.approx(a.value, rel=1e-7, abs=1e-9)
        np.testing.assert_allclose(b.u, a.u, atol=1e-6)
        more = on | (rng.random(R) < 0.3)  # a child: the parent's rows and some more
        child_upper = np.where(more, np.where(on, upper, rng.normal(scale=0.6, size=R)), np.inf)
        c, e = joint.solve(child_upper), blocks.solve(child_upper, b.active)
        calls += 1
        assert c.status == e.status
        if c.status == 1:
            assert e.value == pytest.approx(c.value, rel=1e-7, abs=1e-9)
    assert statuses == {1, -1}  # both outcomes met
    assert blocks.solves == calls  # one per node, not per block


@pytest.mark.parametrize("seed", range(3))
def test_l1_blocks_equal_the_joint_lp(seed):
    """The L1 node LPs (u = u⁺ − u⁻, HiGHS) block by block against one joint LP."""
    from stmpc.planning.l1_bnb import _build

    rng = np.random.default_rng(10 + seed)
    _, A, lo, hi, groups = _separable(rng, (3, 2, 3), 6)
    w = rng.uniform(0.5, 2.0, size=A.shape[1])
    joint = _build(A, lo, hi, w)
    found = components(None, A)
    assert sorted(map(tuple, found)) == sorted(map(tuple, groups))
    blocks = BlockQP(None, A, lo, hi, found,
                     lambda cols, rows: _build(A[np.ix_(rows, cols)], lo[cols], hi[cols], w[cols]))
    statuses = set()
    for _ in range(30):
        upper = np.where(rng.random(A.shape[0]) < 0.5,
                         rng.normal(scale=0.6, size=A.shape[0]), np.inf)
        a, b = joint.solve(upper), blocks.solve(upper)
        assert a.status == b.status
        statuses.add(a.status)
        if a.status == 1:
            assert b.value == pytest.approx(a.value, rel=1e-7, abs=1e-9)
            assert float(w @ np.abs(b.u)) == pytest.approx(b.value, rel=1e-7, abs=1e-9)
    assert statuses == {1, -1}


def test_a_linear_term_splits_with_the_blocks():
    rng = np.random.default_rng(7)
    H, A, lo, hi, _ = _separable(rng, (2, 3), 4)
    f = rng.normal(size=H.shape[0])
    joint = RowSwitchedQP(H, f, A, lo, hi)
    blocks = node_qp(H, A, lo, hi, f)
    assert isinstance(blocks, BlockQP)
    for _ in range(20):
        upper = np.where(rng.random(A.shape[0]) < 0.4,
                         rng.normal(scale=0.8, size=A.shape[0]), np.inf)
        a, b = joint.solve(upper), blocks.solve(upper)
        assert a.status == b.status
        if a.status == 1:
            assert b.value == pytest.approx(a.value, rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_a_bound_below_the_optimum_answers_no_solution(seed):
    """``bound``: status −1 when the optimum is above it, the same optimum when below; for
    blocks (no linear term) too, where each block gets the node's bound."""
    rng = np.random.default_rng(20 + seed)
    H, A, lo, hi, _ = _separable(rng, (3, 3), 5)
    joint = RowSwitchedQP(H, np.zeros(H.shape[0]), A, lo, hi)
    blocks = node_qp(H, A, lo, hi)
    met = 0
    for _ in range(20):
        upper = np.where(rng.random(A.shape[0]) < 0.5,
                         rng.normal(scale=0.5, size=A.shape[0]), np.inf)
        ref = joint.solve(upper)
        if ref.status != 1 or ref.value < 1e-6:
            continue
        met += 1
        for solver in (joint, blocks):
            assert solver.solve(upper, bound=0.9 * ref.value).status == -1
            above = solver.solve(upper, bound=1.1 * ref.value)
            assert above.status == 1
            assert above.value == pytest.approx(ref.value, rel=1e-7)
        assert joint.solve(upper).value == pytest.approx(ref.value, rel=1e-9)  # bound reset
    assert met >= 3
