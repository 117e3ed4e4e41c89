"""Fuzzing the task language: random and mutated text in, a task or a positioned SpecError out.

Whatever the text, :func:`~stmpc.spec.parser.parse_task` and
:func:`~stmpc.spec.parser.parse_state_formula` either return a formula that the rest of the
spec layer can use (normal form, regions, printing, hashing, all without a RecursionError), or
raise :class:`~stmpc.errors.SpecError` whose message names the position in the text. Any other
exception (ValueError, RecursionError, OverflowError, …) fails the test.
"""

from __future__ import annotations

import math

from fuzz_strategies import (
    FUZZ,
    FUZZ_EXAMPLES,
    NAMES,
    VALID_TASKS,
    grammar_text,
    mutated,
    state_texts,
    task_texts,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from stmpc.errors import SpecError
from stmpc.spec.ast import Always, Eventually, Task
from stmpc.spec.normal_form import normalize
from stmpc.spec.parser import MAX_TIME, parse_state_formula, parse_task
from stmpc.spec.printing import format_state_formula, format_task, without_text
from stmpc.spec.regions import region_of


def check_positioned(err: SpecError, text: str) -> None:
    """A text error carries a position inside the text, shown in the message."""
    assert err.text == text
    assert err.position is not None and 0 <= err.position <= len(text), err.position
    assert f"(at position {err.position})" in str(err)
    assert err.reason and "\n" not in err.reason


def check_task_is_usable(task: Task, text: str, horizon: int | None) -> None:
    """The parsed task normalises, has regions, prints, re-parses to itself and hashes."""
    assert isinstance(task, Task) and task.text == text
    assert all(0 <= part.interval.a <= part.interval.b <= MAX_TIME for part in task.parts)
    if horizon is not None:
        assert task.end <= horizon
    form = normalize(task, len(NAMES), horizon)
    for i, sub in enumerate(form.subtasks):
        form.keep_region(i)
        if sub.kind == "U":
            form.witness_region(i)
    hash(task)
    repr(task)
    again = parse_task(format_task(task, NAMES), NAMES, horizon)
    assert without_text(again) == without_text(task)


horizons = st.one_of(st.none(), st.integers(0, 30), st.sampled_from([MAX_TIME, 10**400]))
bad_horizons = st.sampled_from([-1, 2.5, math.nan, math.inf, "5", [5], 10**5000 * -1, object()])
bad_names = st.sampled_from(["zv", ("z", "z"), ("F",), ("2x",), 5, None, [1], ("z", "inf")])


# --------------------------------------------------------------------------- (a) token soup
@FUZZ
@given(text=grammar_text(), horizon=horizons)
def test_grammar_aware_text_gives_a_usable_task_or_a_positioned_spec_error(text, horizon):
    try:
        task = parse_task(text, NAMES, horizon)
    except SpecError as err:
        check_positioned(err, text)
        return
    check_task_is_usable(task, text, horizon)


# --------------------------------------------------------------------------- (b) mutations
@FUZZ
@given(text=mutated(task_texts), horizon=st.one_of(st.none(), st.integers(0, 25)))
def test_mutated_valid_tasks_give_a_usable_task_or_a_positioned_spec_error(text, horizon):
    try:
        task = parse_task(text, NAMES, horizon)
    except SpecError as err:
        check_positioned(err, text)
        return
    check_task_is_usable(task, text, horizon)


@settings(FUZZ, max_examples=max(50, FUZZ_EXAMPLES // 4))
@given(text=st.one_of(grammar_text(), st.sampled_from(VALID_TASKS)),
       horizon=st.one_of(horizons, bad_horizons), names=st.one_of(st.just(NAMES), bad_names))
def test_bad_horizons_and_state_names_are_spec_errors(text, horizon, names):
    try:
        parse_task(text, names, horizon)
    except SpecError as err:
        if err.position is not None:
            check_positioned(err, text)


# --------------------------------------------------------------------------- (c) state formulae
def without_operator(text: str) -> str:
    """``text`` without a leading ``G[0,1]``/``F[0,1]`` (the pathological texts have one)."""
    return text.removeprefix("G[0,1] ").removeprefix("F[0,1] ")


@FUZZ
@given(text=st.one_of(grammar_text().map(without_operator), mutated(state_texts)))
def test_state_formula_text_gives_a_usable_formula_or_a_positioned_spec_error(text):
    try:
        formula = parse_state_formula(text, NAMES)
    except SpecError as err:
        check_positioned(err, text)
        return
    region = region_of(formula, len(NAMES))
    assert region.dim == len(NAMES)
    hash(formula)
    again = parse_state_formula(format_state_formula(formula, NAMES), NAMES)
    assert without_text(again) == without_text(formula)
    # the same formula under a temporal operator is a task with that body (unless the added
    # parentheses pass the nesting limit)
    for op, cls in (("F", Eventually), ("G", Always)):
        try:
            task = parse_task(f"{op}[0, 1] ({text}\n)", NAMES)
        except SpecError as err:
            assert err.reason.startswith("nested too deeply"), err
            continue
        assert isinstance(task.parts[0], cls)
        assert without_text(task.parts[0].body) == without_text(formula)
