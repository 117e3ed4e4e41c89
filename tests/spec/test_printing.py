"""Printing tasks and state formulae: exact text for hand-made cases and the parse round trip
over a few hundred random formulae."""

from __future__ import annotations

import numpy as np
import pytest
from spec_random import random_state_formula, random_task, state_names

from stmpc.spec.ast import TRUE, And, Eventually, Interval, Not, Or, Predicate, Task
from stmpc.spec.parser import parse_state_formula, parse_task
from stmpc.spec.printing import (
    format_number,
    format_predicate,
    format_state_formula,
    format_task,
    format_temporal,
    without_text,
)

NAMES = ("z", "vz")
DRONE = "F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & (z in [13,23]) U'[12,20] (z in [11,15])"
A, B, C = (Predicate((1.0, 0.0), 1.0), Predicate((0.0, 1.0), 2.0), Predicate((1.0, 1.0), 3.0))


@pytest.mark.parametrize(
    ("value", "text"),
    [(12.0, "12"), (-0.0, "0"), (0.1, "0.1"), (-2.5, "-2.5"), (1e15, "1000000000000000.0"),
     (1e16, "1e+16"), (123456789.125, "123456789.125"), (5e-324, "5e-324"),
     (1 / 3, "0.3333333333333333")],
)
def test_format_number_is_shortest_exact(value, text):
    assert format_number(value) == text
    assert float(text) == value


@pytest.mark.parametrize(
    ("coeffs", "bound", "text"),
    [
        ((1.0, 0.0), 12.0, "z >= 12"),
        ((-1.0, 0.0), -14.0, "z <= 14"),
        ((-1.0, -0.5), 2.0, "z + 0.5*vz <= -2"),
        ((-1.0, 1.0), 3.0, "-z + vz >= 3"),
        ((-2.0, 0.5), -3.0, "-2*z + 0.5*vz >= -3"),
        ((2.0, -1.0), 0.0, "2*z - vz >= 0"),
        ((0.0, 0.0), 1.0, "0 >= 1"),
        ((1e-300, -0.0), 0.25, "1e-300*z >= 0.25"),
    ],
)
def test_format_predicate_from_numbers(coeffs, bound, text):
    predicate = Predicate(coeffs, bound, "ignored text")
    assert format_predicate(predicate, NAMES) == text
    assert without_text(parse_state_formula(text, NAMES)) == without_text(predicate)


@pytest.mark.parametrize(
    ("formula", "text"),
    [
        (TRUE, "true"),
        (Not(TRUE), "!true"),
        (Not(Not(TRUE)), "!!true"),
        (Not(A), "!(z >= 1)"),
        (And((A, B)), "z >= 1 & vz >= 2"),
        (And((And((A, B)), C)), "z >= 1 & vz >= 2 & z + vz >= 3"),
        (And((A, And((B, C)))), "z >= 1 & (vz >= 2 & z + vz >= 3)"),
        (And((Or((A, B)), C)), "(z >= 1 | vz >= 2) & z + vz >= 3"),
        (Or((And((A, B)), C)), "(z >= 1 & vz >= 2) | z + vz >= 3"),
        (Not(And((A, B))), "!(z >= 1 & vz >= 2)"),
        (And((A, Predicate((-1.0, -0.0), -4.0))), "z in [1, 4]"),
        (And((Predicate((1.0, 0.0), 3.0), Predicate((-1.0, 0.0), -1.0))), "z >= 3 & z <= 1"),
        (Not(And((A, Predicate((-1.0, 0.0), -4.0)))), "!(z in [1, 4])"),
    ],
)
def test_format_state_formula_exact_text_and_round_trip(formula, text):
    assert format_state_formula(formula, NAMES) == text
    assert without_text(parse_state_formula(text, NAMES)) == without_text(formula)


def test_non_binary_connectives_print_as_equivalent_chains():
    assert format_state_formula(And((A, B, C)), NAMES) == "z >= 1 & vz >= 2 & z + vz >= 3"
    assert format_state_formula(Or((A,)), NAMES) == "z >= 1"
    assert format_state_formula(And(()), NAMES) == "true"
    assert format_state_formula(Or(()), NAMES) == "!true"
    reparsed = without_text(parse_state_formula(format_state_formula(Or((A, B, C)), NAMES), NAMES))
    assert reparsed == Or((Or((A, B)), C))


def test_drone_task_prints_canonically():
    task = parse_task(DRONE, NAMES)
    text = format_task(task, NAMES)
    assert text == (
        "F[0, 8] (z in [12, 14]) & G[0, 8] (z in [5, 15]) & "
        "(z in [13, 23]) U'[12, 20] (z in [11, 15])"
    )
    assert parse_task(text, NAMES).parts[0].body.children[0].text == "z in [12, 14]"
    assert without_text(parse_task(text, NAMES)) == without_text(task)


def test_true_body_prints_bare():
    task = Task((Eventually(Interval(0, 3), TRUE),))
    assert format_task(task, NAMES) == "F[0, 3] true"


def test_without_text_clears_every_text():
    task = parse_task(DRONE, NAMES)
    bare = without_text(task)
    assert bare.text == ""
    assert all(p.text == "" for p in bare.parts[0].body.children)
    assert bare != task


@pytest.mark.parametrize("n", [1, 2, 3])
def test_random_tasks_round_trip_through_text(n):
    rng = np.random.default_rng(1000 + n)
    names = state_names(n)
    for _ in range(150):
        task = random_task(rng, n)
        text = format_task(task, names)
        parsed = parse_task(text, names, horizon=30)
        assert without_text(parsed) == without_text(task), text
        assert format_task(parsed, names) == text  # printing is a fixed point


def test_random_state_formulae_round_trip_through_text():
    rng = np.random.default_rng(7)
    for _ in range(300):
        formula = random_state_formula(rng, 2, depth=4)
        text = format_state_formula(formula, NAMES)
        assert without_text(parse_state_formula(text, NAMES)) == without_text(formula), text


def test_round_trip_can_fail_when_a_number_is_printed_inexactly():
    # Guard that the round-trip test is able to fail: a 6-digit print loses the value.
    value = 0.1 + 0.2
    assert float(f"{value:g}") != value
    assert float(format_number(value)) == value


def test_printing_rejects_what_is_not_a_formula():
    with pytest.raises(TypeError, match="not a state formula"):
        format_state_formula("z >= 1", NAMES)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="not a temporal formula"):
        format_temporal(TRUE, NAMES)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="not a task or formula"):
        without_text(3)
    with pytest.raises(ValueError, match="1 coefficients for 2 state names"):
        format_predicate(Predicate((1.0,), 0.0), NAMES)
