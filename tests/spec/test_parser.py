"""The task language parser: hand-worked predicates and tasks, and every error path with its
message and position (DESIGN.md §1, §3.2)."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
from spec_random import random_task

from stmpc.errors import SpecError
from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    Interval,
    Not,
    Or,
    Predicate,
    Task,
    Until,
    UntilPrime,
)
from stmpc.spec.normal_form import normalize
from stmpc.spec.parser import MAX_DEPTH, MAX_NESTING, MAX_TIME, parse_state_formula, parse_task
from stmpc.spec.printing import format_task, without_text
from stmpc.spec.regions import region_of

NAMES = ("z", "vz")
DRONE = "F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & (z in [13,23]) U'[12,20] (z in [11,15])"


def P(a: float, b: float, bound: float) -> Predicate:
    """Predicate ``a z + b vz − bound ≥ 0`` without text."""
    return Predicate((float(a), float(b)), float(bound))


def box(lo: float, hi: float) -> And:
    """``z in [lo, hi]`` without text."""
    return And((P(1, 0, lo), P(-1, 0, -hi)))


def state(text: str) -> object:
    return without_text(parse_state_formula(text, NAMES))


# --------------------------------------------------------------------------- predicates
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("z >= 12", P(1, 0, 12)),
        ("12 <= z", P(1, 0, 12)),  # μ = z − 12
        ("z <= 14", P(-1, 0, -14)),  # μ = 14 − z
        ("2*z - 0.5*vz <= 3", P(-2, 0.5, -3)),  # μ = 3 − 2z + 0.5vz
        ("z - vz >= 2*z + 1", P(-1, -1, 1)),  # μ = −z − vz − 1
        ("-(z - 1) <= 3", P(1, 0, -2)),  # μ = 3 + z − 1
        ("(z - 1) * 2 <= 3", P(-2, 0, -5)),  # μ = 3 − 2z + 2
        ("z/4 + 3*(vz - 2) >= 1", P(0.25, 3, 7)),  # μ = z/4 + 3vz − 7
        ("1e-3*z >= .5", P(0.001, 0, 0.5)),
        ("2.5E+2 * vz >= -1.", P(0, 250, -1)),
        ("2^3 * z >= 1", P(8, 0, 1)),
        ("2**-1 * z >= 1", P(0.5, 0, 1)),
        ("+z >= --1", P(1, 0, 1)),
        ("3 >= 2", P(0, 0, -1)),  # constant predicate μ = 1
        ("((z)) >= vz", P(1, -1, 0)),
        ("0*z + vz >= 0", P(0, 1, 0)),
    ],
)
def test_predicate_coefficients_are_hand_worked(text, expected):
    assert state(text) == expected


def test_predicate_text_is_the_source_slice():
    formula = parse_state_formula("  z>=1 &   2*vz <= z  ", NAMES)
    assert [p.text for p in formula.children] == ["z>=1", "2*vz <= z"]


def test_range_is_a_conjunction_of_two_predicates_sharing_the_slice():
    formula = parse_state_formula("z in [12, 14]", NAMES)
    assert formula == And(
        (
            Predicate((1.0, 0.0), 12.0, "z in [12, 14]"),
            Predicate((-1.0, 0.0), -14.0, "z in [12, 14]"),
        )
    )
    assert state("z - vz in [-1, 2*3]") == And((P(1, -1, -1), P(-1, 1, -6)))
    assert state("z in [3, 3]") == And((P(1, 0, 3), P(-1, 0, -3)))


def test_no_negative_zero_in_parsed_numbers():
    p = parse_state_formula("-z >= 0", NAMES)
    assert all(np.signbit(c) == (c < 0) for c in p.coeffs)
    assert not np.signbit(p.bound)


# --------------------------------------------------------------------------- Boolean structure
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("true", TRUE),
        ("false", Not(TRUE)),
        ("!true", Not(TRUE)),
        ("z >= 1 & vz >= 2 & true", And((And((P(1, 0, 1), P(0, 1, 2))), TRUE))),
        ("z >= 1 & (vz >= 2 & true)", And((P(1, 0, 1), And((P(0, 1, 2), TRUE))))),
        ("z >= 1 | vz >= 2 & true", Or((P(1, 0, 1), And((P(0, 1, 2), TRUE))))),
        ("(z >= 1 | vz >= 2) & true", And((Or((P(1, 0, 1), P(0, 1, 2))), TRUE))),
        ("!z >= 1 & vz >= 2", And((Not(P(1, 0, 1)), P(0, 1, 2)))),
        ("!(z >= 1 | vz >= 2)", Not(Or((P(1, 0, 1), P(0, 1, 2))))),
        ("not z >= 1 and vz >= 2 or true", Or((And((Not(P(1, 0, 1)), P(0, 1, 2))), TRUE))),
        ("~z >= 1 && vz >= 2 || true", Or((And((Not(P(1, 0, 1)), P(0, 1, 2))), TRUE))),
        ("!!true", Not(Not(TRUE))),
        ("z in [1, 2] & vz >= 0", And((box(1, 2), P(0, 1, 0)))),
    ],
)
def test_boolean_precedence_and_binary_left_association(text, expected):
    assert state(text) == expected


# --------------------------------------------------------------------------- tasks
def test_drone_task_is_hand_built():
    expected = Task(
        (
            Eventually(Interval(0, 8), box(12, 14)),
            Always(Interval(0, 8), box(5, 15)),
            UntilPrime(Interval(12, 20), box(13, 23), box(11, 15)),
        )
    )
    task = parse_task(DRONE, NAMES, horizon=20)
    assert without_text(task) == expected
    assert task.text == DRONE
    assert task.parts[0].body.children[0].text == "z in [12,14]"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("F[0,8] z >= 12", (Eventually(Interval(0, 8), P(1, 0, 12)),)),
        ("G [ 2 , 5 ] ( vz <= 1 )", (Always(Interval(2, 5), P(0, -1, -1)),)),
        ("z >= 1 U[0,3] z >= 2", (Until(Interval(0, 3), P(1, 0, 1), P(1, 0, 2)),)),
        ("true U'[1,1] z >= 2", (UntilPrime(Interval(1, 1), TRUE, P(1, 0, 2)),)),
        (
            "eventually[0,2] z >= 1 and always[0,3] (z <= 4)",
            (Eventually(Interval(0, 2), P(1, 0, 1)), Always(Interval(0, 3), P(-1, 0, -4))),
        ),
        ("z >= 1 until[0,2] z >= 3", (Until(Interval(0, 2), P(1, 0, 1), P(1, 0, 3)),)),
        (
            "(F[0,1] z >= 1 & G[0,2] z >= 0) & F[3,4] z >= 2",
            (
                Eventually(Interval(0, 1), P(1, 0, 1)),
                Always(Interval(0, 2), P(1, 0, 0)),
                Eventually(Interval(3, 4), P(1, 0, 2)),
            ),
        ),
        (
            "!z >= 1 U[0,2] (z >= 2 | vz >= 0)",
            (Until(Interval(0, 2), Not(P(1, 0, 1)), Or((P(1, 0, 2), P(0, 1, 0)))),),
        ),
    ],
)
def test_task_structure(text, expected):
    task = parse_task(text, NAMES)
    assert without_text(task).parts == expected


def test_bound_on_the_horizon_is_accepted():
    assert parse_task("F[0,20] z >= 1", NAMES, horizon=20).end == 20


# --------------------------------------------------------------------------- errors
def at(text: str, marker: str, nth: int = 0) -> int:
    """Position of the ``nth`` occurrence of ``marker`` in ``text``."""
    pos = -1
    for _ in range(nth + 1):
        pos = text.index(marker, pos + 1)
    return pos


TASK_ERRORS = [
    # (text, reason fragment, marker of the expected position, occurrence, horizon)
    ("F[0,8] y >= 1", "unknown state name 'y' (known: z, vz)", "y", 0, None),
    ("F[0,8] (G[0,2] z >= 1)", "temporal operators cannot be nested", "G", 0, None),
    ("G[0,8] (z >= 1 & F[0,2] z >= 3)", "temporal operators cannot be nested", "F", 0, None),
    ("(F[0,2] z >= 1) U[0,3] z >= 2", "temporal operators cannot be nested", "F", 0, None),
    ("z >= 1 U[0,3] (z >= 2 U'[0,1] z >= 3)", "temporal operators cannot be nested", "U'", 0,
     None),
    ("F[0,1] G[0,1] z >= 1", "temporal operators cannot be nested", "G", 0, None),
    ("F[5,3] z >= 1", "empty interval [5, 3]", "[", 0, None),
    ("F[-1,3] z >= 1", "non-negative integer, got a negative number", "-", 0, None),
    ("F[0,2.5] z >= 1", "non-negative integer, got '2.5'", "2.5", 0, None),
    ("F[0,1e1] z >= 1", "non-negative integer, got '1e1'", "1e1", 0, None),
    ("F[0,z] z >= 1", "non-negative integer, got 'z'", "z", 0, None),
    ("F[] z >= 1", "non-negative integer, got ']'", "]", 0, None),
    ("G[0,1] z*vz >= 1", "non-linear term: a product of states 'z*vz'", "*", 0, None),
    ("G[0,1] (z + 1)*(vz - 1) >= 0", "non-linear term: a product of states", "*", 0, None),
    ("G[0,1] z^2 >= 1", "non-linear term: a power of a state", "^", 0, None),
    ("G[0,1] z**2 >= 1", "non-linear term: a power of a state", "**", 0, None),
    ("G[0,1] 2^z >= 1", "non-linear term: a power of a state", "^", 0, None),
    ("G[0,1] 1/z >= 1", "non-linear term: division by a state", "/", 0, None),
    ("G[0,1] z/(vz + 1) >= 1", "non-linear term: division by a state", "/", 0, None),
    ("G[0,1] z/0 >= 1", "division by zero", "0", 1, None),
    ("F[0,8] (z >= 12", "this '(' is never closed", "(", 0, None),
    ("F[0,8] ((z >= 12)", "this '(' is never closed", "(", 0, None),
    ("F[0,8] -(z - 1 <= 3", "this '(' is never closed", "(", 0, None),
    ("F[0,8] z >= 12)", "this ')' has no matching '('", ")", 0, None),
    ("F[0,8] )", "this ')' has no matching '('", ")", 0, None),
    ("G[0,1] z >= )", "this ')' has no matching '('", ")", 0, None),
    ("F[0,25] z >= 1", "time bound 25 is past the horizon T = 20", "25", 0, 20),
    ("F[0,2] z >= 1 & z >= 0 U[3,21] z >= 2", "time bound 21 is past the horizon T = 20", "21",
     0, 20),
    ("F[0,8] z >= 1 | G[0,8] z <= 5", "disjunction of temporal formulae", "|", 0, None),
    ("z >= 3 or F[0,1] z >= 1", "disjunction of temporal formulae", "or", 0, None),
    ("F[0,1] z >= 3 & F[0,1] z >= 1 | z >= 0", "disjunction of temporal", "|", 0, None),
    ("z >= 0 | z >= 1 | G[0,1] true", "disjunction of temporal", "|", 1, None),
    ("!F[0,8] z >= 1", "a temporal formula cannot be negated", "!", 0, None),
    ("not (F[0,1] z >= 1 & G[0,1] z >= 0)", "a temporal formula cannot be negated", "not", 0,
     None),
    ("z >= 1", "a task needs a temporal operator", "z", 0, None),
    ("(z >= 1 & vz <= 2)", "a task needs a temporal operator", "(", 0, None),
    ("F[0,1] z >= 1 & vz <= 2", "this state formula has no temporal operator", "vz", 0, None),
    ("z >= 1 & z >= 2 U[0,1] z >= 3", "this state formula has no temporal operator", "z", 0,
     None),
    ("F[0,1] z >= 1 z", "unexpected 'z' after the end of the formula", "z", 1, None),
    ("F[0,1] z >= 1 ]", "unexpected ']' after the end of the formula", "]", 1, None),
    ("F[0,1] (z >= 1 vz >= 2)", "unexpected 'vz' inside parentheses", "vz", 0, None),
    ("", "empty task", "", 0, None),
    ("   ", "empty task", "", 0, None),
    ("G[0,1] z <= inf", "non-finite number 'inf'", "inf", 0, None),
    ("G[0,1] z <= NaN", "non-finite number 'NaN'", "NaN", 0, None),
    ("G[0,1] z <= 1e999", "non-finite number", "1e999", 0, None),
    ("G[0,1] 1e200*1e200*z >= 0", "non-finite coefficient", "1e200", 0, None),
    ("G[0,1] z >= 10^400", "constant power is not a finite real number", "^", 0, None),
    ("G[0,1] z >= (-1)^0.5", "constant power is not a finite real number", "^", 0, None),
    ("G[0,1] z < 1", "strict comparison '<' is not supported: predicates are closed", "<", 0,
     None),
    ("G[0,1] z > 1", "use <= or >=", ">", 0, None),
    ("G[0,1] z == 1", "'==' is not a predicate of the fragment", "==", 0, None),
    ("G[0,1] z = 1", "write an equality as 'e in [c, c]'", "=", 0, None),
    ("G[0,1] z != 1", "'!=' is not a predicate", "!=", 0, None),
    ("G[0,1] 0 <= z <= 5", "chained comparison", "<=", 1, None),
    ("G[0,1] z in [14, 12]", "empty range [14, 12]", "[", 1, None),
    ("G[0,1] z in [vz, 3]", "the bounds of 'in [lo, hi]' must be numbers", "vz", 0, None),
    ("G[0,1] z in 3", "expected '[' after 'in', got '3'", "3", 0, None),
    ("G[0,1] z in [1 2]", "expected ',' between the bounds of the range", "2", 0, None),
    ("G[0,1] z in [1, 2", "expected ']' to close the range, got the end of the input", "", 0,
     None),
    ("G[0,1] z >= 1 $", "unexpected character '$'", "$", 0, None),
    ("G[0,1] z' >= 1", "unexpected character \"'\"", "'", 0, None),
    ("G[0,1] z", "expected a comparison (<=, >= or in) after the expression, got the end", "", 0,
     None),
    ("G[0,1] z & vz >= 1", "expected a comparison (<=, >= or in)", "&", 0, None),
    ("G[0,1] z >= *", "expected a number, a state name or '(', got '*'", "*", 0, None),
    ("G[0,1] (z + 1 vz) <= 2", "expected ')' to close the expression, got 'vz'", "vz", 0, None),
    ("G[0,1] z >= F", "unexpected keyword 'F' inside a predicate", "F", 0, None),
    ("G[0,1] ]", "expected a formula, got ']'", "]", 1, None),
    ("F z >= 1", "expected '[' (the time interval of F), got 'z'", "z", 0, None),
    ("F[0 8] z >= 1", "expected ',' between the two time bounds, got '8'", "8", 0, None),
    ("F[0,8 z >= 1", "expected ']' to close the time interval, got 'z'", "z", 0, None),
    ("z >= 1 U z >= 2", "expected '[' (the time interval of U), got 'z'", "z", 1, None),
]


@pytest.mark.parametrize(("text", "reason", "marker", "nth", "horizon"), TASK_ERRORS)
def test_task_error_names_reason_and_position(text, reason, marker, nth, horizon):
    with pytest.raises(SpecError) as info:
        parse_task(text, NAMES, horizon)
    err = info.value
    expected = len(text) if marker == "" and text.strip() else at(text, marker, nth)
    if not text.strip():
        expected = 0
    assert reason in err.reason
    assert err.position == expected
    assert err.text == text
    assert f"(at position {expected})" in str(err)
    assert str(err).splitlines()[-1] == "  " + " " * expected + "^"


def test_state_formula_with_temporal_operator_is_rejected_at_the_operator():
    with pytest.raises(SpecError, match="cannot contain temporal operators") as info:
        parse_state_formula("z >= 0 & F[0,1] z >= 1", NAMES)
    assert info.value.position == 9
    with pytest.raises(SpecError, match="cannot contain temporal operators") as info:
        parse_state_formula("z >= 0 U[0,1] z >= 1", NAMES)
    assert info.value.position == 7


def test_empty_state_formula_is_rejected():
    with pytest.raises(SpecError, match="empty state formula") as info:
        parse_state_formula(" ", NAMES)
    assert info.value.position == 0


@pytest.mark.parametrize(
    ("names", "reason"),
    [
        (("F", "vz"), "state name 'F' is a reserved word"),
        (("z", "in"), "state name 'in' is a reserved word"),
        (("z", "inf"), "state name 'inf' is a reserved word"),
        (("z", "z"), "state names ['z'] appear more than once"),
        (("z", "v z"), "state name 'v z' is not an identifier"),
        (("z", "2x"), "state name '2x' is not an identifier"),
        ("zv", "must be a sequence of names"),
    ],
)
def test_bad_state_names_are_rejected(names, reason):
    with pytest.raises(SpecError) as info:
        parse_task("G[0,1] true", names)
    assert reason in info.value.reason


@pytest.mark.parametrize("horizon", [-1, 2.5])
def test_bad_horizon_is_rejected(horizon):
    with pytest.raises(SpecError, match="horizon must be a non-negative integer"):
        parse_task("G[0,1] true", NAMES, horizon)


def test_non_string_input_is_rejected():
    with pytest.raises(SpecError, match="expected the task as a string"):
        parse_task(None, NAMES)  # type: ignore[arg-type]


def test_state_names_give_the_coefficient_order():
    task = parse_task("G[0,1] 2*a - c >= 1", ("c", "b", "a"))
    assert without_text(task.parts[0].body) == Predicate((-1.0, 0.0, 2.0), 1.0)


# --------------------------------------------------------------------------- regressions (fuzzing)
@pytest.mark.parametrize(
    ("prefix", "body", "suffix", "unit"),
    [
        ("(", "z >= 1", ")", 1),  # 10,000 nested parentheses around a formula
        ("(", "z", ")", 1),  # ... around an expression
        ("!", "z >= 1", "", 1),
        ("not ", "z >= 1", "", 4),
        ("-", "z >= 1", "", 1),
    ],
)
def test_ten_thousand_nested_levels_are_a_spec_error_not_a_recursion_error(prefix, body, suffix,
                                                                          unit):
    text = "G[0,1] " + prefix * 10_000 + body + (suffix * 10_000 + " >= 1" if body == "z"
                                                   else suffix * 10_000)
    with pytest.raises(SpecError, match="nested too deeply") as info:
        parse_task(text, NAMES)
    assert info.value.position == len("G[0,1] ") + MAX_NESTING * unit


def test_long_power_tower_is_a_spec_error_not_a_recursion_error():
    text = "G[0,1] z >= " + "2^" * 10_000 + "1"
    with pytest.raises(SpecError, match="nested too deeply") as info:
        parse_task(text, NAMES)
    assert info.value.position == text.index("^") + 2 * MAX_NESTING


def test_nesting_at_the_limits_parses_and_every_consumer_walks_it():
    text = "G[0,1] " + "(" * MAX_NESTING + "z >= 1" + ")" * MAX_NESTING
    assert without_text(parse_task(text, NAMES).parts[0].body) == P(1, 0, 1)
    deep_not = "G[0,1] " + "!" * MAX_DEPTH + "z >= 1"
    chain = "G[0,1] (" + " & ".join(["z >= 1"] * (MAX_DEPTH + 1)) + ")"
    for text in (deep_not, chain):
        task = parse_task(text, NAMES)
        normalize(task, 2).witness_region  # noqa: B018
        region_of(task.parts[0].body, 2)
        copy.deepcopy(task)
        pickle.loads(pickle.dumps(task))
        hash(task)
        repr(task)
        assert without_text(parse_task(format_task(task, NAMES), NAMES)) == without_text(task)


@pytest.mark.parametrize(
    ("text", "marker", "nth"),
    [  # the outermost "!" of 101; the 101st "&" of a chain of 102; the 100th "&" between ranges
        ("G[0,1] " + "!" * (MAX_DEPTH + 1) + "z >= 1", "!", 0),
        ("G[0,1] (" + " & ".join(["z >= 1"] * (MAX_DEPTH + 2)) + ")", "&", MAX_DEPTH),
        ("G[0,1] (" + " | ".join(["z >= 1"] * (MAX_DEPTH + 2)) + ")", "|", MAX_DEPTH),
        ("G[0,1] (" + " & ".join(["z in [0, 1]"] * (MAX_DEPTH + 1)) + ")", "&", MAX_DEPTH - 1),
    ],
    ids=["not", "and", "or", "ranges"],
)
def test_state_formula_deeper_than_the_limit_is_rejected_where_it_passes_it(text, marker, nth):
    """Past MAX_DEPTH connectives, region_of, repr, pickle and deepcopy would recurse too far."""
    with pytest.raises(SpecError, match="nested too deeply: more than 100 connectives") as info:
        parse_task(text, NAMES)
    assert info.value.position == at(text, marker, nth)


def test_time_bound_with_thousands_of_digits_is_a_spec_error_not_a_value_error():
    text = "F[0," + "9" * 5000 + "] z >= 1"
    with pytest.raises(SpecError, match="is too large") as info:
        parse_task(text, NAMES)
    assert info.value.position == 4
    assert len(str(info.value)) < 2 * len(text) + 200


def test_time_bounds_up_to_max_time_are_accepted_and_beyond_rejected():
    assert parse_task(f"F[0,{MAX_TIME}] z >= 1", NAMES).end == MAX_TIME
    assert parse_task("F[0," + "0" * 5000 + "3] z >= 1", NAMES).end == 3
    with pytest.raises(SpecError, match=f"time bound {MAX_TIME + 1} is too large"):
        parse_task(f"F[0,{MAX_TIME + 1}] z >= 1", NAMES)


@pytest.mark.parametrize(
    ("horizon", "shown"),
    [(math.nan, "nan"), (math.inf, "inf"), ("5", "'5'"), ([5], "[5]"), (True, "True"),
     (-(10**5000), "-an integer of about 5000 digits")],
    ids=["nan", "inf", "string", "list", "bool", "huge-int"],
)
def test_horizon_of_the_wrong_type_is_a_spec_error_not_a_value_error(horizon, shown):
    with pytest.raises(SpecError) as info:
        parse_task("G[0,1] true", NAMES, horizon)
    assert info.value.reason == f"the horizon must be a non-negative integer, got {shown}"


def test_integral_float_horizon_is_still_accepted():
    assert parse_task("F[0,20] z >= 1", NAMES, horizon=20.0).end == 20


@pytest.mark.parametrize("names", [5, None, 2.5])
def test_state_names_that_are_not_a_sequence_are_a_spec_error_not_a_type_error(names):
    with pytest.raises(SpecError, match="state names must be a sequence of names"):
        parse_task("G[0,1] true", names)


@pytest.mark.parametrize("digit", ["\u0663", "\uff11", "\u09e7"])
def test_non_ascii_digits_are_not_numbers(digit):
    text = f"F[0,{digit}] z >= 1"
    with pytest.raises(SpecError, match="unexpected character") as info:
        parse_task(text, NAMES)
    assert info.value.position == 4
    with pytest.raises(SpecError, match="unexpected character"):
        parse_state_formula(f"z >= {digit}", NAMES)


# --------------------------------------------------------------------------- fuzzing
VOCABULARY = [
    "z", "vz", "y", "1", "2.5", "-", "+", "*", "/", "^", "(", ")", "[", "]", ",", "<=", ">=",
    "<", "==", "&", "|", "!", "in", "true", "F", "G", "U", "U'", "[0,3]", "[2,1]", "F[0,2]",
    "G[1,4]", "U[0,2]", "U'[1,3]", "z >= 1", "(z in [1, 2])", "inf", "$",
]


def test_random_token_soup_raises_only_spec_errors_and_round_trips_when_it_parses():
    rng = np.random.default_rng(20261213)
    parsed = 0
    for _ in range(3000):
        words = rng.choice(VOCABULARY, size=int(rng.integers(1, 12)))
        text = " ".join(words)
        try:
            task = parse_task(text, NAMES, horizon=10)
        except SpecError as err:
            assert err.position is not None and 0 <= err.position <= len(text)
            continue
        parsed += 1
        again = parse_task(format_task(task, NAMES), NAMES, horizon=10)
        assert without_text(again) == without_text(task)
    assert parsed > 0


def test_mutated_valid_tasks_raise_only_spec_errors_and_round_trip_when_they_parse():
    rng = np.random.default_rng(4242)
    inserts = list("()[],&|!-+*/^<>=' $0123456789.ezv") + [" U'[0,1] ", " F[0,2] ", " in "]
    outcomes = {"parsed": 0, "rejected": 0}
    for _ in range(1500):
        text = format_task(random_task(rng, 2, horizon=10), NAMES)
        for _ in range(int(rng.integers(1, 3))):
            k = int(rng.integers(len(text)))
            op = rng.integers(3)
            if op == 0:
                text = text[:k] + text[k + 1 :]
            elif op == 1:
                text = text[:k] + str(rng.choice(inserts)) + text[k:]
            else:
                text = text[:k] + text[k + 1 : k + 2] + text[k : k + 1] + text[k + 2 :]
        try:
            task = parse_task(text, NAMES, horizon=10)
        except SpecError as err:
            assert err.position is not None and 0 <= err.position <= len(text), text
            outcomes["rejected"] += 1
            continue
        outcomes["parsed"] += 1
        again = parse_task(format_task(task, NAMES), NAMES, horizon=10)
        assert without_text(again) == without_text(task), text
    assert min(outcomes.values()) > 100, outcomes
