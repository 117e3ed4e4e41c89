"""The Python builder gives the parser's objects (compared with ``without_text``, or exactly when
the text is spelled canonically), and rejects what the parser rejects."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.errors import SpecError
from stmpc.spec.ast import TRUE, And, Not, Or, Predicate, Task
from stmpc.spec.builder import (
    F,
    G,
    LinearExpr,
    StateSpace,
    U,
    U_prime,
    always,
    eventually,
    task,
    until,
    until_prime,
)
from stmpc.spec.parser import parse_state_formula, parse_task
from stmpc.spec.printing import format_task, without_text

NAMES = ("z", "vz")
S = StateSpace(NAMES)
z, vz = S.variables


def parsed(text: str) -> object:
    return without_text(parse_state_formula(text, NAMES))


def test_drone_task_equals_the_parsed_one():
    built = task(
        F(0, 8, z.within(12, 14)),
        G(0, 8, z.within(5, 15)),
        U_prime(12, 20, z.within(13, 23), z.within(11, 15)),
    )
    text = "F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & (z in [13,23]) U'[12,20] (z in [11,15])"
    assert without_text(built) == without_text(parse_task(text, NAMES, 20))
    canonical = format_task(built, NAMES)
    assert parse_task(canonical, NAMES).parts == built.parts  # texts agree too
    assert built.text == ""


@pytest.mark.parametrize(
    ("built", "text"),
    [
        (z >= 12, "z >= 12"),
        (12 <= z, "12 <= z"),
        (2 * z - 0.5 * vz <= 3, "2*z - 0.5*vz <= 3"),
        (z - vz >= 2 * z + 1, "z - vz >= 2*z + 1"),
        (-(z - 1) <= 3, "-(z - 1) <= 3"),
        ((z - 1) * 2 <= 3, "(z - 1) * 2 <= 3"),
        (z / 4 + 3 * (vz - 2) >= 1, "z/4 + 3*(vz - 2) >= 1"),
        (1e-3 * z >= 0.5, "1e-3*z >= .5"),
        (1 - z >= vz, "1 - z >= vz"),
        (S.constant(3) >= 2, "3 >= 2"),
        (z.within(-1, 2), "z in [-1, 2]"),
        ((z >= 1) & (vz <= 2) & (z <= 5), "z >= 1 & vz <= 2 & z <= 5"),
        ((z >= 1) & ((vz <= 2) & (z <= 5)), "z >= 1 & (vz <= 2 & z <= 5)"),
        (~(z >= 1) | (vz >= 0), "!(z >= 1) | vz >= 0"),
        ((z >= 1) | (vz >= 0) & TRUE, "z >= 1 | vz >= 0 & true"),
        (~TRUE, "false"),
        (z.within(1, 2) & (vz >= 0), "z in [1, 2] & vz >= 0"),
    ],
)
def test_builder_state_formulae_equal_the_parsed_ones(built, text):
    assert without_text(built) == parsed(text)


@pytest.mark.parametrize(
    ("built", "text"),
    [
        (F(0, 8, z >= 12), "F[0,8] z >= 12"),
        (eventually(0, 8, z >= 12), "eventually[0,8] z >= 12"),
        (always(1, 3, vz <= 1), "G[1,3] vz <= 1"),
        (U(0, 3, z >= 1, z >= 2), "z >= 1 U[0,3] z >= 2"),
        (until(0, 3, z >= 1, z >= 2), "z >= 1 until[0,3] z >= 2"),
        (until_prime(2, 4, TRUE, vz >= 0), "true U'[2,4] vz >= 0"),
        (F(0, 1, z >= 1) & G(0, 2, z >= 0) & F(3, 4, z >= 2),
         "F[0,1] z >= 1 & G[0,2] z >= 0 & F[3,4] z >= 2"),
        (F(0, 1, z >= 1) & (G(0, 2, z >= 0) & F(3, 4, z >= 2)),
         "F[0,1] z >= 1 & (G[0,2] z >= 0 & F[3,4] z >= 2)"),
        (task(task(F(0, 1, z >= 1)), G(0, 2, ~(z >= 3) | (vz >= 1))),
         "F[0,1] z >= 1 & G[0,2] (!(z >= 3) | vz >= 1)"),
    ],
)
def test_builder_tasks_equal_the_parsed_ones(built, text):
    built = built if isinstance(built, Task) else task(built)
    assert without_text(built) == without_text(parse_task(text, NAMES))


def test_builder_text_is_canonical():
    assert (z >= 12).text == "z >= 12"
    assert (z <= 14).text == "z <= 14"
    assert (2 * z - 0.5 * vz <= 3).text == "-2*z + 0.5*vz >= -3"
    assert [p.text for p in z.within(12, 14).children] == ["z in [12, 14]"] * 2
    assert (12 <= z) == Predicate((1.0, 0.0), 12.0, "z >= 12")


def test_state_space_access():
    assert S["z"].coeffs == (1.0, 0.0) and S.vz.coeffs == (0.0, 1.0)
    assert S.names == NAMES
    with pytest.raises(SpecError, match=r"unknown state name 'y' \(known: z, vz\)"):
        S["y"]
    with pytest.raises(AttributeError, match="unknown state name"):
        S.y  # noqa: B018


def test_numpy_scalars_combine_with_expressions():
    p = np.float64(2.0) * z + np.int64(1) <= np.float64(3.0)
    assert without_text(p) == Predicate((-2.0, 0.0), -2.0)


@pytest.mark.parametrize(
    ("make", "reason"),
    [
        (lambda: z * vz, "non-linear term: a product"),
        (lambda: z / vz, "non-linear term: division by an expression with states"),
        (lambda: 1 / z, "non-linear term: division"),
        (lambda: z / 0, "division by zero"),
        (lambda: z**2, "non-linear term: powers"),
        (lambda: z < 1, "strict comparison '<'"),
        (lambda: z > 1, "strict comparison '>'"),
        (lambda: z == 1, "'==' is not a predicate"),
        (lambda: z != 1, "'!=' is not a predicate"),
        (lambda: z.within(3, 1), "empty range [3, 1]"),
        (lambda: z.within(vz, 1), "bounds of within(lo, hi) must be numbers"),
        (lambda: F(0, 2, F(0, 1, z >= 1)), "temporal operators cannot be nested"),
        (lambda: U(0, 2, z >= 0, G(0, 1, z >= 1)), "temporal operators cannot be nested"),
        (lambda: G(3, 1, z >= 1), "reversed or empty"),
        (lambda: G(-1, 1, z >= 1), "starts before 0"),
        (lambda: G(0, 1.5, z >= 1), "integer bounds"),
        (lambda: ~F(0, 1, z >= 1), "a temporal formula cannot be negated"),
        (lambda: F(0, 1, z >= 1) | G(0, 1, z >= 1), "disjunction of temporal formulae"),
        (lambda: (z >= 0) | G(0, 1, z >= 1), "disjunction of temporal formulae"),
        (lambda: (z >= 0) & G(0, 1, z >= 1), "needs a temporal operator"),
        (lambda: F(0, 1, z >= 1) & (z >= 0), "needs a temporal operator"),
        (lambda: task(F(0, 1, z >= 1), z >= 0), "needs a temporal operator"),
        (lambda: task(), "at least one temporal sub-formula"),
        (lambda: z + StateSpace(("a", "b")).a, "expressions over different states"),
        (lambda: StateSpace(("F", "x")), "reserved word"),
        (lambda: StateSpace(("x", "x")), "appear more than once"),
        (lambda: F(0, 1, 3), "expected a state formula"),
    ],
)
def test_builder_rejects_what_is_outside_the_fragment(make, reason):
    with pytest.raises(SpecError) as info:
        make()
    assert reason in str(info.value)


@pytest.mark.parametrize(
    "make",
    [
        lambda: (z >= 1) & 3,
        lambda: (z >= 1) | "a",
        lambda: z + "a",
        lambda: "a" + z,
        lambda: z - "a",
        lambda: "a" - z,
        lambda: z * "a",
        lambda: z / "a",
        lambda: "a" / z,
        lambda: z >= "a",
        lambda: z <= "a",
        lambda: z + True,
    ],
)
def test_non_formula_operands_are_left_to_python(make):
    with pytest.raises(TypeError):
        make()


def test_task_parts_must_be_temporal_formulae():
    with pytest.raises(SpecError, match="a task part must be a temporal formula, got int"):
        task(3)  # type: ignore[arg-type]
    assert repr(S) == "StateSpace(('z', 'vz'))"


def test_builder_connectives_are_binary_like_the_parser():
    a, b, c = z >= 1, vz >= 2, z >= 3
    assert a & b & c == And((And((a, b)), c))
    assert a | b | c == Or((Or((a, b)), c))
    assert ~a == Not(a)


def test_linear_expression_arithmetic_is_hand_worked():
    e = 3 * (z - 2 * vz) / 2 + 1 - (vz - 4)
    assert isinstance(e, LinearExpr)
    assert e.coeffs == (1.5, -4.0) and e.const == 5.0
    assert (+e).coeffs == e.coeffs and (-e).const == -5.0
    assert S.constant(2).is_constant and not z.is_constant
