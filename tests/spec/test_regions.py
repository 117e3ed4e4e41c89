"""DNF regions of state formulae: exact structure on hand-made cases, and robustness equal to a
direct recursive evaluation on random formulae and points."""

from __future__ import annotations

import numpy as np
import pytest
from spec_random import random_state_formula

from stmpc.errors import SpecError
from stmpc.spec.ast import And, Not, Or, Predicate, StateFormula, TrueFormula
from stmpc.spec.parser import parse_state_formula
from stmpc.spec.regions import MAX_DISJUNCTS, region_of

NAMES = ("z", "vz")


def direct(formula: StateFormula, x: np.ndarray) -> np.ndarray:
    """ρ by recursion over the tree for points ``x`` of shape (N, n): μ, −, min, max."""
    if isinstance(formula, Predicate):
        return x @ np.asarray(formula.coeffs) - formula.bound
    if isinstance(formula, TrueFormula):
        return np.full(len(x), np.inf)
    if isinstance(formula, Not):
        return -direct(formula.child, x)
    if not formula.children:
        return np.full(len(x), np.inf if isinstance(formula, And) else -np.inf)
    values = np.array([direct(child, x) for child in formula.children])
    return values.min(axis=0) if isinstance(formula, And) else values.max(axis=0)


def region(text: str):
    return region_of(parse_state_formula(text, NAMES), 2)


def rows(conjunction) -> set[tuple[float, ...]]:
    return {(*c, b) for c, b in zip(conjunction.coeffs.tolist(), conjunction.bounds.tolist(),
                                    strict=True)}


def test_true_and_not_true():
    assert region("true").is_true and not region("true").is_false
    assert region("!true").is_false and not region("!true").is_true
    assert region("!!true").is_true
    x = np.zeros((3, 2))
    assert np.all(region("true").robustness(x) == np.inf)
    assert np.all(region("!true").robustness(x) == -np.inf)
    assert region_of(And(()), 2).is_true and region_of(Or(()), 2).is_false
    assert region_of(Not(Or(())), 2).is_true and region_of(Not(And(())), 2).is_false


def test_range_is_one_polyhedron_of_two_rows():
    (d,) = region("z in [12, 14]").disjuncts
    assert rows(d) == {(1.0, 0.0, 12.0), (-1.0, 0.0, -14.0)}
    H, h = d.as_halfspaces()
    np.testing.assert_array_equal(H, -d.coeffs)
    np.testing.assert_array_equal(h, -d.bounds)


def test_negation_is_pushed_onto_predicates_by_de_morgan():
    # ¬(z ≥ 1 ∧ vz ≥ 2) = (−z + 1 ≥ 0) ∨ (−vz + 2 ≥ 0): two one-row disjuncts
    disjuncts = region("!(z >= 1 & vz >= 2)").disjuncts
    assert [rows(d) for d in disjuncts] == [{(-1.0, 0.0, -1.0)}, {(0.0, -1.0, -2.0)}]
    (d,) = region("!(z >= 1 | vz >= 2)").disjuncts
    assert rows(d) == {(-1.0, 0.0, -1.0), (0.0, -1.0, -2.0)}
    assert [rows(d) for d in region("!!(z >= 1)").disjuncts] == [{(1.0, 0.0, 1.0)}]


def test_conjunction_distributes_over_disjunction():
    disjuncts = region("(z >= 1 | z <= -1) & (vz >= 1 | vz <= -1)").disjuncts
    assert len(disjuncts) == 4 and all(d.n_rows == 2 for d in disjuncts)
    assert len(region("(z >= 1 | true) & vz >= 0").disjuncts) == 2
    assert region("(z >= 1 | true) & vz >= 0").is_true is False
    assert region("z >= 1 & !true").is_false


def test_satisfaction_is_closed_on_both_sides_of_a_boundary():
    inside, outside = region("z in [1, 2]"), region("!(z in [1, 2])")
    for z in (1.0, 2.0):
        x = np.array([z, 0.0])
        assert bool(inside.holds(x)) and bool(outside.holds(x))  # closed complement
    assert not bool(inside.holds(np.array([0.999, 0.0])))
    assert bool(inside.holds(np.array([0.999, 0.0]), tol=0.01))


def test_robustness_of_a_union_is_the_max_of_the_mins():
    r = region("z in [0, 1] | z in [3, 4]")
    x = np.array([[0.5, 0.0], [2.0, 0.0], [3.25, 9.0], [-1.0, 0.0]])
    np.testing.assert_array_equal(r.robustness(x), [0.5, -1.0, 0.25, -1.0])
    assert r.robustness(np.array([0.5, 0.0])).shape == ()


@pytest.mark.parametrize("n", [1, 2, 3])
def test_dnf_robustness_equals_direct_recursion_on_random_formulae(n):
    rng = np.random.default_rng(50 + n)
    for _ in range(150):
        formula = random_state_formula(rng, n, depth=4)
        x = rng.normal(scale=rng.choice([0.1, 1.0, 100.0]), size=(40, n))
        got = region_of(formula, n).robustness(x)
        np.testing.assert_allclose(got, direct(formula, x), rtol=1e-12, atol=0.0)


def test_dnf_robustness_equals_direct_recursion_on_parsed_formulae():
    texts = [
        "!(z >= 1 & (vz <= 2 | !(z + vz >= 0))) | z in [3, 4]",
        "!(!(z >= 0) & !(vz >= 0))",
        "(z >= 1 | vz >= 1) & (z <= 2 | vz <= -1) & !(z - vz in [0, 1])",
    ]
    x = np.random.default_rng(9).uniform(-5, 5, size=(400, 2))
    for text in texts:
        formula = parse_state_formula(text, NAMES)
        np.testing.assert_allclose(region_of(formula, 2).robustness(x), direct(formula, x),
                                   rtol=1e-12)


def test_too_many_disjuncts_are_refused():
    factor = Or((Predicate((1.0,), 0.0), Predicate((-1.0,), 1.0)))
    formula = factor
    for _ in range(int(np.log2(MAX_DISJUNCTS))):
        formula = And((formula, factor))
    with pytest.raises(SpecError, match="disjuncts"):
        region_of(formula, 1)


def test_dimension_mismatch_is_refused():
    with pytest.raises(SpecError, match="has 1 coefficients, the state has 2"):
        region_of(Predicate((1.0,), 0.0), 2)
    with pytest.raises(SpecError, match="not a state formula"):
        region_of("z >= 1", 2)  # type: ignore[arg-type]
