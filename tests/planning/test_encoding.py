"""Unrolling of the I-remaining formula and the solver-free simplification of its tree."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from conftest import z_in
from stmpc.planning.encoding import encode_formula
from stmpc.planning.instance import instantiate
from stmpc.planning.planner import planner_for
from stmpc.spec.ast import Always, Interval, Or, Task, UntilPrime
from stmpc.spec.normal_form import normalize


def rows_at(enc, rows):
    """``(instant, coeffs, bound)`` of each row id, for readable assertions."""
    return sorted((int(enc.instants[r]), tuple(enc.coeffs[r]), float(enc.bounds[r]))
                  for r in rows)


def test_drone_at_t0_has_one_witness_disjunction_per_until(drone_scenario):
    form = drone_scenario.normal_form
    enc = encode_formula(form, form.all_indices, 0)
    assert len(enc.root.disjunctions) == 2
    f_disj, u_disj = (enc.disjunctions[d] for d in enc.root.disjunctions)
    assert len(f_disj.alternatives) == 9  # F[0,8]: witnesses 0..8
    assert len(u_disj.alternatives) == 9  # U'[12,20]: witnesses 12..20
    # G[0,8] z in [5,15]: two rows at each of the instants 0..8, in the root
    root = rows_at(enc, enc.root.rows)
    assert len(root) == 18 and {s for s, _, _ in root} == set(range(9))
    # witness s* = 15 of the U': keep z in [13,23] at 12..15 and reach z in [11,15] at 15
    alt = rows_at(enc, u_disj.alternatives[3].rows)
    keep = [(s, a, b) for s, a, b in alt if (a, b) in (((1.0, 0.0), 13.0), ((-1.0, 0.0), -23.0))]
    assert sorted({s for s, _, _ in keep}) == [12, 13, 14, 15]
    reach = [(s, a, b) for s, a, b in alt if (a, b) in (((1.0, 0.0), 11.0), ((-1.0, 0.0), -15.0))]
    assert [s for s, _, _ in reach] == [15, 15]
    # witness alternatives share their keep rows (same row ids)
    first = set(u_disj.alternatives[0].rows)
    assert first & set(u_disj.alternatives[5].rows)


def test_windows_start_at_the_current_instant_and_ended_tasks_vanish(drone_scenario):
    form = drone_scenario.normal_form
    enc = encode_formula(form, form.all_indices, 14)
    # F and G ended at 8: only the U', witnesses 14..20, keep from 14
    assert enc.root.rows == ()
    (u_disj,) = (enc.disjunctions[d] for d in enc.root.disjunctions)
    assert len(u_disj.alternatives) == 7
    assert min(int(enc.instants[r]) for r in u_disj.alternatives[0].rows) == 14
    assert encode_formula(form, frozenset({0, 1}), 9).n_rows == 0


def test_disjunctive_state_formulae_become_nested_disjunctions():
    keep = Or((z_in(13, 23), z_in(1, 2)))
    task = Task((UntilPrime(Interval(2, 4), keep, z_in(11, 15)),
                 Always(Interval(0, 1), Or((z_in(0, 1), z_in(5, 9))))))
    form = normalize(task, 2, 5)
    enc = encode_formula(form, form.all_indices, 0)
    (wid,) = [d for d in enc.root.disjunctions if enc.disjunctions[d].label.startswith("witness")]
    witness = enc.disjunctions[wid]
    assert len(witness.alternatives) == 3
    # the keep disjunction at instant 2 is shared by the witnesses 2, 3 and 4
    shared = set(witness.alternatives[0].disjunctions)
    assert shared <= set(witness.alternatives[1].disjunctions)
    assert shared <= set(witness.alternatives[2].disjunctions)
    assert [len(a.disjunctions) for a in witness.alternatives] == [1, 2, 3]
    # sub-disjunctions have smaller ids; G's disjunction at each of its instants is in the root
    for alt in witness.alternatives:
        assert all(d < wid for d in alt.disjunctions)
    assert len(enc.root.disjunctions) == 3


def instance(sc, t, x, K, indices=None, **kw):
    form = sc.normal_form
    planner = planner_for(sc)
    return instantiate(planner.rows(t, form.all_indices if indices is None else indices),
                       np.asarray(x, float), K, **kw)


def test_simplification_drops_witnesses_that_cannot_hold(drone_scenario):
    inst = instance(drone_scenario, 0, drone_scenario.x0, 0.15)
    tree = inst.tree
    # F: z_0 = 6 is no witness, z_1 <= 7.25 and z_2 <= 9.75 cannot reach 12: 6 witnesses left
    assert sorted(len(a) for a in tree.alternatives) == [6, 9]
    assert tree.false_reason == ""


def test_current_instant_rows_are_constants(drone_scenario):
    sc = drone_scenario
    # z_t = 12.05 at t = 8 is the F witness with margin 0: the F disjunction disappears
    inst = instance(sc, 8, [12.05, 0.0], 0.3)
    assert len(inst.tree.root) == 1  # only the U' witness is left to choose
    # z_t = 11.95 at t = 8: no F witness is left
    inst = instance(sc, 8, [11.95, 0.0], 0.3)
    assert "witness of U' sub-task 0" in inst.tree.false_reason
    # G violated at t
    inst = instance(sc, 3, [4.0, 0.0], 0.1)
    assert "G sub-task 1 at t=3" in inst.tree.false_reason


def test_variable_margin_instance_keeps_rows_open(drone_scenario):
    sc = drone_scenario
    inst = instance(sc, 0, sc.x0, None)
    assert inst.margin is None
    assert sorted(len(a) for a in inst.tree.alternatives) == [8, 9]  # only s = 0 is constant
    lo, hi = inst.margin_bounds()
    assert lo < 0 < 1.0 < hi
    at_t = instance(sc, 0, sc.x0, None, margin_at_t=True)
    assert sorted(len(a) for a in at_t.tree.alternatives) == [9, 9]


def test_big_m_is_the_box_bound_of_the_row(drone_scenario):
    """For the F row ``z_3 ≥ 12 + K``: over U the state can reach z_3 ∈ [−1.5, 13.5], over
    X it is ≥ 0, so the largest violation is ``12 + K − 0``."""
    sc = drone_scenario
    K = 0.15
    inst = instance(sc, 0, sc.x0, K)
    compiled = planner_for(sc).rows(0, sc.normal_form.all_indices)
    enc = compiled.encoding
    (r,) = [r for r in range(enc.n_rows)
            if enc.instants[r] == 3 and tuple(enc.coeffs[r]) == (1.0, 0.0)
            and enc.bounds[r] == 12.0]
    row = compiled.n_hard + r
    assert np.isclose(inst.viol0[row] + K * inst.shift[row], 12.0 + K)
    assert np.isclose(compiled.u_max[row] - inst.beta[row], 13.5 + K)  # the U-box bound


def test_first_input_rows_are_appended_and_checked(drone_scenario):
    sc = drone_scenario
    choices = [[(np.array([[1.0]]), np.array([0.3])), (np.array([[-1.0]]), np.array([-2.0]))]]
    inst = instance(sc, 0, sc.x0, 0.15, first_input_choices=choices)
    assert inst.A.shape[0] == instance(sc, 0, sc.x0, 0.15).A.shape[0] + 2
    assert len(inst.tree.root) == 3
    np.testing.assert_array_equal(inst.A[-1], np.r_[-1.0, np.zeros(19)])
    # an alternative that every input in U satisfies makes the disjunction vanish
    always = [[(np.array([[1.0]]), np.array([5.0])), (np.array([[1.0]]), np.array([0.0]))]]
    assert len(instance(sc, 0, sc.x0, 0.15, first_input_choices=always).tree.root) == 2


def test_trees_are_cached_by_row_status(drone_scenario):
    sc = drone_scenario
    sc2 = replace(sc)  # a distinct scenario object: its own planner and caches
    a = instance(sc2, 0, sc2.x0, 0.15)
    b = instance(sc2, 0, sc2.x0 + [0.01, 0.0], 0.15)
    assert a.tree is b.tree  # the same rows are constant, dead or trivially true
