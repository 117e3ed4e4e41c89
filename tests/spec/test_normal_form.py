"""Normal form, index sets, remaining sets (paper Def. 1) and the index update (DESIGN.md §1),
on hand-worked cases and against an independent forward enumeration over sample states."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.errors import SpecError
from stmpc.spec.ast import TRUE, And, Not, Or, Predicate, StateFormula, TrueFormula
from stmpc.spec.normal_form import NormalForm, normalize
from stmpc.spec.parser import parse_task

DRONE = "F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & (z in [13,23]) U'[12,20] (z in [11,15])"
# Hand-worked second task (1-D state x): its U gives a U' (index 0) and a G[0,2] (index 1).
SECOND = "x >= 1 U[2,4] x >= 3 & G[1,3] x <= 5"

fs = frozenset


@pytest.fixture(scope="module")
def drone() -> NormalForm:
    return normalize(parse_task(DRONE, ("z", "vz")), 2, 20)


@pytest.fixture(scope="module")
def second() -> NormalForm:
    return normalize(parse_task(SECOND, ("x",)), 1, 5)


# --------------------------------------------------------------------------- normalize
def test_eventually_becomes_true_until_prime(drone):
    sub = drone.subtasks[0]
    task = parse_task(DRONE, ("z", "vz"))
    assert (sub.kind, sub.a, sub.b, sub.source) == ("U", 0, 8, 0)
    assert sub.keep == TRUE and sub.reach == task.parts[0].body


def test_always_and_until_prime_are_kept(drone):
    task = parse_task(DRONE, ("z", "vz"))
    g, u = drone.subtasks[1], drone.subtasks[2]
    assert (g.kind, g.a, g.b, g.keep, g.reach, g.source) == ("G", 0, 8, task.parts[1].body, None, 1)
    assert (u.kind, u.a, u.b, u.source) == ("U", 12, 20, 2)
    assert (u.keep, u.reach) == (task.parts[2].left, task.parts[2].right)
    assert len(drone.subtasks) == 3 and drone.dim == 2 and drone.horizon == 20


def test_until_becomes_until_prime_and_always_from_zero(second):
    task = parse_task(SECOND, ("x",))
    until, left = task.parts[0], task.parts[0].left
    u, g, g2 = second.subtasks
    assert (u.kind, u.a, u.b, u.keep, u.reach, u.source) == ("U", 2, 4, left, until.right, 0)
    assert (g.kind, g.a, g.b, g.keep, g.source) == ("G", 0, 2, left, 0)
    assert (g2.kind, g2.a, g2.b, g2.source) == ("G", 1, 3, 1)


def test_horizon_defaults_to_the_task_end_and_is_checked():
    task = parse_task(DRONE, ("z", "vz"))
    assert normalize(task, 2).horizon == 20
    with pytest.raises(SpecError, match="past the horizon T = 19"):
        normalize(task, 2, 19)


def test_predicates_of_the_wrong_dimension_are_rejected():
    task = parse_task("G[0,1] x >= 1", ("x",))
    with pytest.raises(SpecError, match="has 1 coefficients, the state has 2"):
        normalize(task, 2)


# --------------------------------------------------------------------------- index sets
@pytest.mark.parametrize(
    ("t", "effective", "before", "after"),
    [
        (0, {0, 1}, set(), {2}),
        (8, {0, 1}, set(), {2}),
        (9, set(), {0, 1}, {2}),
        (11, set(), {0, 1}, {2}),
        (12, {2}, {0, 1}, set()),
        (20, {2}, {0, 1}, set()),
        (21, set(), {0, 1, 2}, set()),
    ],
)
def test_drone_index_sets(drone, t, effective, before, after):
    assert drone.effective(t) == fs(effective)
    assert drone.before(t) == fs(before)
    assert drone.after(t) == fs(after)
    assert drone.all_indices == fs({0, 1, 2})


@pytest.mark.parametrize(
    ("indices", "t", "expected", "clause"),
    [
        ({0, 1, 2}, 0, True, "all pending at the start"),
        ({1, 2}, 0, False, "(iii): the U' starting at t = a = 0 must be pending"),
        ({0, 2}, 0, False, "(iii): an effective G must be pending"),
        ({0, 1}, 0, False, "(ii): the U' starting at 12 is after t"),
        ({1, 2}, 5, True, "the F may be done inside its window"),
        ({0, 1, 2}, 5, True, "or not yet"),
        ({2}, 5, False, "(iii): the G is effective until 8"),
        ({2}, 9, True, "after both windows closed"),
        ({0, 2}, 9, False, "(i): the F expired at 8"),
        ({1, 2}, 9, False, "(i): the G expired at 8"),
        (set(), 9, False, "(ii): the U' is still ahead"),
        (set(), 12, False, "(iii): the U' starts at 12"),
        ({2}, 12, True, "the U' pending at its start"),
        (set(), 13, True, "the U' may be done after its start"),
        ({2}, 20, True, "still pending at its deadline"),
        ({2}, 21, False, "(i): the U' expired at 20"),
        (set(), 21, True, "everything done"),
    ],
)
def test_drone_is_remaining_set_clause_by_clause(drone, indices, t, expected, clause):
    assert drone.is_remaining_set(fs(indices), t) is expected, clause


def test_drone_remaining_sets(drone):
    expected = {0: [{0, 1, 2}]}
    expected.update({t: [{1, 2}, {0, 1, 2}] for t in range(1, 9)})
    expected.update({t: [{2}] for t in range(9, 13)})
    expected.update({t: [set(), {2}] for t in range(13, 21)})
    expected[21] = [set()]
    for t, sets in expected.items():
        assert drone.remaining_sets(t) == [fs(s) for s in sets], t
    assert drone.remaining_sets(22) == [] and drone.remaining_sets(-1) == []


def test_second_task_remaining_sets_are_hand_worked(second):
    # t=2: the G[0,2] expires, the U' may be witnessed; t=3: the G[1,3] expires;
    # t=4: the U' deadline; afterwards only the empty set.
    expected = {
        0: [{0, 1, 2}], 1: [{0, 1, 2}], 2: [{0, 1, 2}], 3: [{2}, {0, 2}], 4: [set(), {0}],
        5: [set()], 6: [set()],
    }
    for t, sets in expected.items():
        assert second.remaining_sets(t) == [fs(s) for s in sets], t
    assert second.remaining_sets(7) == []


def test_a_false_witness_leaves_no_remaining_set_after_the_deadline():
    form = normalize(parse_task("(x >= 5) U'[0,2] false", ("x",)), 1, 4)
    assert form.witness_region(0).is_false
    assert [form.remaining_sets(t) for t in range(3)] == [[fs({0})]] * 3
    assert form.remaining_sets(3) == []


# --------------------------------------------------------------------------- update
@pytest.mark.parametrize(
    ("z", "t", "indices", "expected"),
    [
        (13.0, 12, {2}, set()),  # lower boundary of H¹ ∩ H² = [13, 15]: closed
        (15.0, 12, {2}, set()),  # upper boundary
        (14.0, 20, {2}, set()),  # at the deadline
        (12.999, 12, {2}, {2}),  # in H² only
        (15.001, 12, {2}, {2}),  # in H¹ only
        (14.0, 11, {2}, {2}),  # before the window
        (14.0, 21, {2}, {2}),  # after the window
        (12.0, 0, {0, 1, 2}, {1, 2}),  # F witnessed on the boundary of [12, 14]
        (14.0, 8, {0, 1, 2}, {2}),  # F witnessed at its deadline, and the G expires
        (20.0, 8, {0, 1, 2}, {0, 2}),  # the G is dropped at b = 8 whatever the state
        (20.0, 7, {0, 1, 2}, {0, 1, 2}),  # ... but not before
        (11.99, 3, {0, 1, 2}, {0, 1, 2}),
        (13.0, 5, {1, 2}, {1, 2}),  # the U' is not effective yet
    ],
)
def test_drone_update(drone, z, t, indices, expected):
    x = np.array([z, 7.0])  # the velocity plays no part
    assert drone.update(fs(indices), x, t) == fs(expected)


def test_second_task_update_at_the_until_start(second):
    assert second.update(fs({0, 1, 2}), np.array([3.0]), 2) == fs({2})
    assert second.update(fs({0, 1, 2}), np.array([2.999]), 2) == fs({0, 2})
    assert second.update(fs({0, 1, 2}), np.array([3.0]), 1) == fs({0, 1, 2})
    assert second.update(fs({0, 2}), np.array([9.0]), 3) == fs()  # witness; G[1,3] expires
    assert second.update(fs({0, 2}), np.array([0.5]), 3) == fs({0})  # φ1 fails: kept


def test_witness_and_keep_regions(drone):
    witness = drone.witness_region(2)
    assert [bool(witness.holds(np.array([z, 0.0]))) for z in (12.99, 13, 15, 15.01)] == [
        False, True, True, False
    ]
    assert drone.keep_region(0).is_true
    assert bool(drone.reach_region(0).holds(np.array([12.0, 0.0])))
    with pytest.raises(ValueError, match="sub-task 1 is a G"):
        drone.reach_region(1)


def test_current_constraints_and_pending_until(drone):
    regions = drone.current_constraints(fs({0, 1, 2}), 0)
    assert len(regions) == 2 and regions[0].is_true
    assert [bool(regions[1].holds(np.array([z, 0.0]))) for z in (4.99, 5, 15, 15.01)] == [
        False, True, True, False
    ]
    (keep,) = drone.current_constraints(fs({2}), 12)
    assert bool(keep.holds(np.array([23.0, 0.0]))) and not bool(keep.holds(np.array([12.9, 0])))
    assert drone.current_constraints(fs({2}), 10) == []
    assert drone.pending_until(fs({0, 1, 2}), 5) == [0]
    assert drone.pending_until(fs({2}), 12) == [2]
    assert drone.pending_until(fs({2}), 10) == []


# --------------------------------------------------------------------------- independent oracle
def robustness(formula: StateFormula, x: np.ndarray) -> float:
    """Direct recursive robustness (closed predicates, ¬ negates)."""
    if isinstance(formula, Predicate):
        return float(np.dot(formula.coeffs, x) - formula.bound)
    if isinstance(formula, TrueFormula):
        return np.inf
    if isinstance(formula, Not):
        return -robustness(formula.child, x)
    values = [robustness(child, x) for child in formula.children]
    if isinstance(formula, And):
        return min(values, default=np.inf)
    assert isinstance(formula, Or)
    return max(values, default=-np.inf)


def update_by_definition(form: NormalForm, indices: frozenset, x: np.ndarray, t: int) -> frozenset:
    """DESIGN.md §1, written out again: drop an effective U' in H¹ ∩ H², a G at its b."""
    out = set(indices)
    for i in indices:
        sub = form.subtasks[i]
        if not sub.a <= t <= sub.b:
            continue
        if sub.kind == "G" and t == sub.b:
            out.discard(i)
        if sub.kind == "U" and min(robustness(sub.keep, x), robustness(sub.reach, x)) >= 0:
            out.discard(i)
    return frozenset(out)


def remaining_by_definition(form: NormalForm, indices: frozenset, t: int) -> bool:
    """Paper Def. 1, written out again."""
    subs = form.subtasks
    return (
        all(not subs[i].b < t for i in indices)
        and all(i in indices for i, s in enumerate(subs) if t < s.a)
        and all(
            i in indices
            for i, s in enumerate(subs)
            if s.a <= t <= s.b and (s.kind == "G" or s.a == t)
        )
    )


def reachable_by_sampling(form: NormalForm, points: np.ndarray) -> list[set[frozenset]]:
    """Remaining sets reachable from 𝓘 when the state visits the sample points."""
    table = [{form.all_indices}]
    for t in range(form.horizon + 1):
        nxt = set()
        for indices in table[t]:
            for x in points:
                outcome = update_by_definition(form, indices, x, t)
                if remaining_by_definition(form, outcome, t + 1):
                    nxt.add(outcome)
        table.append(nxt)
    return table


def test_drone_remaining_sets_match_forward_sampling(drone):
    zs = [0, 5, 8, 11, 11.5, 12, 12.5, 13, 13.5, 14, 14.5, 15, 20, 23, 30]
    table = reachable_by_sampling(drone, np.array([[z, 0.0] for z in zs]))
    for t, sets in enumerate(table):
        assert set(drone.remaining_sets(t)) == sets, t


def test_second_task_remaining_sets_match_forward_sampling(second):
    table = reachable_by_sampling(second, np.array([[v] for v in (0, 0.5, 1, 2, 3, 4, 5, 6)]))
    for t, sets in enumerate(table):
        assert set(second.remaining_sets(t)) == sets, t


def test_update_matches_the_definition_on_random_states(drone):
    rng = np.random.default_rng(3)
    for _ in range(500):
        t = int(rng.integers(0, 22))
        options = drone.remaining_sets(t) or [fs()]
        indices = options[int(rng.integers(len(options)))]
        x = np.array([rng.choice([13.0, 15.0, 12.0, 14.0]) if rng.random() < 0.3
                      else rng.uniform(0, 30), rng.uniform(-5, 5)])
        assert drone.update(indices, x, t) == update_by_definition(drone, indices, x, t)


def test_possible_updates_cover_every_value_update_takes():
    # Disjoint witness regions: no single state drops both, but listing it is only conservative.
    form = normalize(parse_task("F[2,3] x >= 5 & F[2,3] x <= 1", ("x",)), 1, 4)
    table = reachable_by_sampling(form, np.array([[v] for v in (0, 1, 3, 5, 6)]))
    assert fs() not in table[3]  # no state is both >= 5 and <= 1
    assert table[3] <= set(form.remaining_sets(3))
    assert fs({0}) in form.possible_updates(fs({0, 1}), 2)


def test_empty_witness_polyhedron_is_listed_conservatively():
    form = normalize(parse_task("(x >= 5) U'[0,2] (x <= 1)", ("x",)), 1, 4)
    assert fs({0}) in form.possible_updates(fs({0}), 0)
    assert fs({0}) in form.remaining_sets(1)
