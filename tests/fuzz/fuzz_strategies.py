"""Hypothesis strategies for the input fuzz tests: task text and scenario data, valid and broken.

Everything here generates *input* (text, dicts, TOML); the tests decide what must come out.
Shared by ``test_fuzz_parser.py`` and ``test_fuzz_scenario.py``.
"""

from __future__ import annotations

import datetime
import math
import os
import re

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    Interval,
    Not,
    Or,
    Predicate,
    StateFormula,
    Task,
    Until,
    UntilPrime,
)
from stmpc.spec.printing import format_state_formula, format_task

#: Examples a target: 300 in the default suite, 2,000 in CI's full fuzz run
#: (``STMPC_FUZZ_EXAMPLES=2000``, see ``.ci/run``); reproducible (no example database,
#: derandomized), no deadline.
FUZZ_EXAMPLES = int(os.environ.get("STMPC_FUZZ_EXAMPLES", "300"))

FUZZ = settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.filter_too_much],
)

NAMES = ("z", "vz")

VALID_TASKS = (
    "F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & (z in [13,23]) U'[12,20] (z in [11,15])",
    "G[0,3] (z >= 1 | !(vz <= 2)) & F[1,4] (2*z - vz/4 >= -3)",
    "(z - 1) <= 3 U[0,2] vz >= 0 & always [0, 1] true",
    "eventually [2, 5] (not (z in [1, 2]) and vz >= 0.5e1) & G[0,0] (z + vz) * 2 ^ 2 <= 9",
    "F[0,5] (z >= 3 & z <= 1)",
    "z >= 0 U'[0,1] z >= 1 & G[0,2] (false | z <= 10)",
)

VALID_STATE_FORMULAS = (
    "z in [12, 14]",
    "z in [5, 15] & vz >= -1",
    "!(z <= 3) | (vz - z) / 2 >= 0.25",
    "true & not false or (z + 2*vz) * -1 <= 7",
    "-(-(z)) >= 1e-3",
)

#: Words and symbols of the task language, well formed and not.
TOKENS = (
    "z", "vz", "x", "y", "Z", "_", "u", "0", "1", "2.5", ".5", "5.", "1e3", "1E-2", "1e999",
    "-", "+", "*", "/", "^", "**", "(", ")", "[", "]", ",", "<=", ">=", "<", ">", "==", "=",
    "!=", "&", "&&", "|", "||", "!", "~", "in", "and", "or", "not", "true", "false",
    "F", "G", "U", "U'", "'", "eventually", "always", "until", "inf", "nan", "Infinity",
    "[0,3]", "[2,1]", "[0, 20]", "[-1,2]", "[0,1.5]", "[0,1000000000]", "[0," + "9" * 30 + "]",
    "[0," + "9" * 5000 + "]", "F[0,2]", "G[1,4]", "U[0,2]", "U'[1,3]", "z >= 1",
    "(z in [1, 2])", "z in [3, 1]", "0*z >= 1", "9" * 400, "1e308 * 1e308", "0^-1", "2^2^2^2",
    "(-8)^(1/3)", "$", "#", "\\", "\"", "\t", "\n", "\u00a0", "\u2265", "\u0663", "\u00b2",
    "\U0001f600", "\x00", "\ud800",
)


# --------------------------------------------------------------------------- valid formulae
_SPECIAL = (0.0, -0.0, 1.0, -1.0, 0.5, 12.0, 5e-324, 1e-300, 1e300, 123456789.125)


def _number(rng: np.random.Generator) -> float:
    kind = rng.integers(3)
    if kind == 0:
        return float(rng.choice(_SPECIAL))
    if kind == 1:
        return float(rng.integers(-20, 21))
    return float(rng.normal() * 10.0 ** rng.integers(-6, 7))


def _predicate(rng: np.random.Generator) -> Predicate:
    coeffs = tuple(_number(rng) if rng.random() < 0.7 else 0.0 for _ in NAMES)
    return Predicate(coeffs, _number(rng))


def random_state_formula(rng: np.random.Generator, depth: int = 3) -> StateFormula:
    """A random state formula: predicates, ranges, ``true``, ``!``, binary ``&`` and ``|``."""
    roll = rng.random() if depth > 0 else rng.random() * 0.45
    if roll < 0.3:
        return _predicate(rng)
    if roll < 0.37:
        return TRUE
    if roll < 0.45:
        p = _predicate(rng)
        return And((p, Predicate(tuple(-c for c in p.coeffs), -(p.bound + abs(_number(rng))))))
    if roll < 0.6:
        return Not(random_state_formula(rng, depth - 1))
    pair = (random_state_formula(rng, depth - 1), random_state_formula(rng, depth - 1))
    return And(pair) if roll < 0.8 else Or(pair)


def random_task(rng: np.random.Generator, horizon: int = 20) -> Task:
    """One to four temporal parts over random windows inside ``[0, horizon]``."""
    parts = []
    for _ in range(int(rng.integers(1, 5))):
        a = int(rng.integers(0, horizon + 1))
        window = Interval(a, int(rng.integers(a, horizon + 1)))
        kind = (Eventually, Always, Until, UntilPrime)[int(rng.integers(4))]
        if kind in (Eventually, Always):
            parts.append(kind(window, random_state_formula(rng)))
        else:
            parts.append(kind(window, random_state_formula(rng, 2),
                              random_state_formula(rng, 2)))
    return Task(tuple(parts))


_POOL = np.random.default_rng(20261213)
#: Printed valid tasks and state formulae (the bases of the mutation strategies): the
#: hand-written ones and 300 random ones from a fixed seed.
task_texts = st.sampled_from(
    list(VALID_TASKS) + [format_task(random_task(_POOL), NAMES) for _ in range(300)]
)
state_texts = st.sampled_from(
    list(VALID_STATE_FORMULAS)
    + [format_state_formula(random_state_formula(_POOL), NAMES) for _ in range(300)]
)


#: Repeat counts: around the nesting limits, small, and past 10,000.
counts = st.one_of(st.sampled_from([0, 1, 98, 99, 100, 101, 119, 120, 121, 10_000, 12_000]),
                   st.integers(0, 300))
#: Long texts: counts up to 20,000.
lengths = st.one_of(counts, st.integers(0, 20_000))


def repeated(unit: str, body: str) -> st.SearchStrategy[str]:
    """``unit * k + body`` (deep nesting and long runs)."""
    return counts.map(lambda k: unit * k + body)


#: Texts that stress depth and length: 10,000 nested parentheses, ``!!!!…``, ``----…``, long
#: chains of ``&``, very long sums and products.
PATHOLOGICAL = st.one_of(
    counts.map(lambda k: "G[0,1] " + "(" * k + "z >= 1" + ")" * k),
    counts.map(lambda k: "G[0,1] " + "(" * k + "z" + ")" * k + " >= 1"),
    counts.map(lambda k: "G[0,1] (" + "(" * k + "z >= 1" + ")" * (k - 1)),
    counts.map(lambda k: "G[0,1] " + "!(" * k + "z >= 1" + ")" * k),
    repeated("!", "z >= 1").map(lambda s: "G[0,1] " + s),
    repeated("not ", "z >= 1").map(lambda s: "F[0,1] " + s),
    repeated("-", "z >= 1").map(lambda s: "G[0,1] " + s),
    repeated("2^", "1").map(lambda s: "G[0,1] z >= " + s),
    counts.map(lambda k: "G[0,1] (" + " & ".join(["z >= 1"] * k) + ")"),
    counts.map(lambda k: "G[0,1] (" + " | ".join(["!z >= 1"] * k) + ")"),
    counts.map(lambda k: "G[0,1] (" + " & ".join(["z in [0, 1]"] * k) + ")"),
    st.integers(1, 300).map(lambda k: " & ".join(["F[0,3] z >= 1"] * k)),
    lengths.map(lambda k: "G[0,1] " + " + ".join(["z"] * k) + " >= 1"),
    lengths.map(lambda k: "G[0,1] z " + "* 1 " * k + ">= 1"),
    counts.map(lambda k: "G[0,1] z >= 1" + " U[0,1] z >= 1" * k),
)

junk_text = st.text(max_size=4)
token_soup = st.lists(st.one_of(st.sampled_from(TOKENS), junk_text), max_size=30)
separators = st.sampled_from(("", " ", "  ", "\n"))


@st.composite
def grammar_text(draw: st.DrawFn) -> str:
    """Tokens of the language mixed with junk, or a pathological text."""
    if draw(st.integers(0, 9)) == 0:
        return draw(PATHOLOGICAL)
    return draw(separators).join(draw(token_soup))


INSERTS = st.one_of(st.sampled_from(TOKENS),
                    st.sampled_from(list("()[],&|!-+*/^<>=' .e0123456789")),
                    junk_text)


@st.composite
def mutated(draw: st.DrawFn, base: st.SearchStrategy[str]) -> str:
    """``base`` with 1–6 edits: delete, insert, replace, swap, duplicate or cut a slice."""
    text = draw(base)
    for _ in range(draw(st.integers(1, 6))):
        k = draw(st.integers(0, len(text)))
        j = draw(st.integers(k, min(len(text), k + 12)))
        op = draw(st.integers(0, 5))
        if op == 0:
            text = text[:k] + text[k + 1 :]
        elif op == 1:
            text = text[:k] + draw(INSERTS) + text[k:]
        elif op == 2:
            text = text[:k] + draw(INSERTS) + text[j:]
        elif op == 3:
            text = text[:k] + text[k + 1 : k + 2] + text[k : k + 1] + text[k + 2 :]
        elif op == 4:
            text = text[:j] + text[k:j] * draw(st.integers(1, 3)) + text[j:]
        else:
            text = text[:k] if draw(st.booleans()) else text[k:]
    return text


# --------------------------------------------------------------------------- scenario values
HUGE = 10**400

#: One value of every TOML type, and Python values a caller of ``scenario_from_dict`` may pass.
junk_scalar = st.one_of(
    st.integers(4300, 5000).map(lambda k: -(10**k)),  # too long to convert to text
    st.sampled_from([0, 1, -1, 2, 20, 10**9, HUGE, -HUGE, 2**63, True, False,
                     math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 0.5, 1e-12,
                     "", " ", "1.0", "nan", "z", "drone", "uniform", "quadratic", "auto",
                     "F[0,5] (z >= 3 & z <= 1)", "\U0001f600", "\x00",
                     datetime.date(2024, 1, 1), datetime.time(12, 0),
                     datetime.datetime(2024, 1, 1, 12, 0), None, (1, 2), b"bytes"]),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)


def _nested(depth: int) -> list:
    value: list = [1.0]
    for _ in range(depth):
        value = [value]
    return value


junk_value = st.recursive(
    junk_scalar,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=12,
) | st.integers(0, 5_000).map(_nested)


# --------------------------------------------------------------------------- TOML text
TOML_INSERTS = st.one_of(
    st.sampled_from(["=", "[", "]", "[[", "]]", "{", "}", "\"", "'", "\"\"\"", "#", ",", ".",
                     "\n", "\\", "nan", "inf", "-inf", "1e999", "1" + "0" * 400, "0" * 5000,
                     "true", "1979-02-30", "2024-01-01T00:00:00", "-", "+", "_", "0x", "\t",
                     " = [[1.0, 2.0], [3.0]]", " = {a = 1}", "[sets.X]", "[task]\n",
                     "\"\\uD800\"", "\ud800", "\U0001f600", "\x00", "\r"]),
    st.text(max_size=3),
)
_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")


@st.composite
def mutated_toml(draw: st.DrawFn, base: str) -> str:
    """A scenario file with 1–5 edits: characters, whole lines, or one number replaced."""
    text = base
    for _ in range(draw(st.integers(1, 5))):
        op = draw(st.integers(0, 6))
        lines = text.split("\n")
        if op <= 2:
            k = draw(st.integers(0, len(text)))
            if op == 0:
                text = text[:k] + text[k + 1 :]
            elif op == 1:
                text = text[:k] + draw(TOML_INSERTS) + text[k:]
            else:
                text = text[:k] + draw(TOML_INSERTS) + text[k + 1 :]
        elif op == 3:
            i = draw(st.integers(0, len(lines) - 1))
            del lines[i]
            text = "\n".join(lines)
        elif op == 4:
            i = draw(st.integers(0, len(lines) - 1))
            j = draw(st.integers(0, len(lines) - 1))
            lines.insert(j, lines[i])
            text = "\n".join(lines)
        elif op == 5:
            numbers = list(_NUMBER.finditer(text))
            if numbers:
                match = numbers[draw(st.integers(0, len(numbers) - 1))]
                replacement = draw(st.sampled_from(
                    ["nan", "inf", "-inf", "-1", "0", "1e308", "1" + "0" * 400, "\"1\"", "true",
                     "[]", "{}", "[1, 2]", "[[1], [2, 3]]", "1e-320", "-0.0", "2.5"]))
                text = text[: match.start()] + replacement + text[match.end() :]
        else:
            depth = draw(st.one_of(st.integers(1, 50), st.sampled_from([999, 1000, 4_000])))
            text += "\nextra = " + "[" * depth + "1" + "]" * depth + "\n"
    return text


# --------------------------------------------------------------------------- scenario dicts
#: Replacement sets: empty (lower > upper, infeasible A/b), unbounded, degenerate, other sizes.
SET_FAULTS = (
    {"lower": [1.0, 0.0], "upper": [0.0, 1.0]},
    {"lower": [0.0], "upper": [-1.0]},
    {"A": [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], "b": [-1.0, -1.0, 1.0, 1.0]},
    {"A": [[1.0, 0.0], [0.0, 1.0]], "b": [1.0, 1.0]},
    {"A": [[1.0], [-1.0]], "b": [1.0, -2.0]},
    {"A": [[0.0, 0.0]], "b": [-1.0]},
    {"A": [[1e308, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], "b": [1.0, 1.0, 1.0, 1.0]},
    {"A": [[1e-300, 0.0], [-1e-300, 0.0], [0.0, 1.0], [0.0, -1.0]], "b": [1.0, 1.0, 1.0, 1.0]},
    {"A": [], "b": []},
    {"A": [[1.0, 0.0]], "b": []},
    {"lower": [0.0, 0.0], "upper": [0.0, 0.0]},
    {"lower": [-1e308, -1e308], "upper": [1e308, 1e308]},
    {"lower": [0.0, 0.0], "upper": [1.0, 1.0], "A": [[1.0]]},
    {},
)
#: Replacement tasks: regions with no point (in X), windows far past the horizon, junk.
SPEC_FAULTS = (
    "F[0,5] (z >= 3 & z <= 1)",
    "G[0,5] (z >= 3 & z <= 1)",
    "(z >= 0) U'[0,5] (z >= 3 & z <= 1)",
    "(z <= 0) U'[2,5] (z >= 3)",
    "(z <= 0) U[2,5] (z >= 3)",
    "F[0,5] z >= 200",
    "G[0,5] (z >= 200 | z <= -1)",
    "F[0,5] (z >= 200 | z <= 50)",
    "F[0,5] false",
    "G[0,3] !true",
    "F[0,5] (0*z >= 1)",
    "F[0,1000000000] z >= 1",
    "F[0,1000001] z >= 1",
    "F[0," + "9" * 5000 + "] z >= 1",
    "G[0,1] " + "(" * 10_000 + "z >= 1" + ")" * 10_000,
    "G[0,1] " + "!" * 10_000 + "z >= 1",
    "F[0,2] px >= 1",
    "F[0,2] (z >= 12) & G[0,20] vz in [-5, 5]",
)
NEAR_MISS_KEYS = ("nam", "Name", "sytem", "set", "tasks", "controler", "simulations", "A ", "b",
                  "lower", "upper", "x_0", "horizn", "spec", "k", "T_Max", "seed", "runs", "W",
                  "X", "type", "R", "weights", "regions", "\U0001f600", "", "a.b")


def _paths(value, limit: int = 6) -> list[tuple]:
    """Paths into nested dicts and lists (at most ``limit`` deep), the root ``()`` first."""
    out, stack = [], [((), value)]
    while stack:
        path, item = stack.pop()
        out.append(path)
        if len(path) >= limit:
            continue
        if isinstance(item, dict):
            stack.extend(((*path, key), child) for key, child in reversed(item.items()))
        elif isinstance(item, list):
            stack.extend(((*path, i), child) for i, child in reversed(list(enumerate(item))))
    return out


def _get(root, path):
    for part in path:
        root = root[part]
    return root


def _reshaped(draw: st.DrawFn, value: list):
    """``value`` transposed, cut, padded, flattened, wrapped or made ragged."""
    op = draw(st.integers(0, 6))
    if op == 0 and value and all(isinstance(row, list) for row in value):
        width = min(len(row) for row in value)
        return [[row[j] for row in value] for j in range(width)]
    if op == 1 and value:
        return value[:-1]
    if op == 2:
        return value + value[-1:] if value else [[]]
    if op == 3:
        return [item for row in value for item in (row if isinstance(row, list) else [row])]
    if op == 4:
        return [value]
    if op == 5 and value and isinstance(value[0], list):
        return [value[0][:-1], *value[1:]]
    return [*value, draw(junk_scalar)]


def _perturbed(draw: st.DrawFn, value):
    """A number scaled, negated or blown up; a string mutated; anything else replaced."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)) and abs(value) < 1e18:
        return draw(st.sampled_from([-value, value * 1e300, value + 1, value - 1, 0, value * 0.5,
                                     HUGE, value * -1e-300, int(value)]))
    if isinstance(value, str):
        return draw(st.one_of(mutated(st.just(value)), st.sampled_from(SPEC_FAULTS)))
    return draw(junk_value)


@st.composite
def mutated_data(draw: st.DrawFn, base: dict) -> dict:
    """A deep copy of ``base`` with 1–4 random faults: junk values of every type, deleted and
    added keys, reshaped arrays, perturbed numbers and strings, faulty sets and tasks."""
    import copy

    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(data)
        path = draw(st.sampled_from(paths[1:]))
        parent, last = _get(data, path[:-1]), path[-1]
        value = parent[last]
        op = draw(st.integers(0, 7))
        if op == 0:
            parent[last] = draw(junk_value)
        elif op == 1:
            del parent[last]
        elif op == 2:
            target = value if isinstance(value, dict) else parent
            if isinstance(target, dict):
                target[draw(st.sampled_from(NEAR_MISS_KEYS))] = draw(junk_value)
            else:
                target.append(draw(junk_value))
        elif op == 3 and isinstance(value, list):
            parent[last] = _reshaped(draw, value)
        elif op == 4:
            parent[last] = _perturbed(draw, value)
        elif op == 5 and len(path) >= 2 and path[0] == "sets" and isinstance(parent, dict):
            data["sets"][path[1]] = copy.deepcopy(draw(st.sampled_from(SET_FAULTS)))
        elif op == 6:
            data.setdefault("task", {})
            if isinstance(data["task"], dict):
                faulty = draw(st.integers(0, 2)) > 0
                data["task"]["spec"] = draw(st.sampled_from(SPEC_FAULTS) if faulty
                                            else mutated(task_texts))
        else:
            other = draw(st.sampled_from(paths[1:]))
            if other[: len(path)] != path and path[: len(other)] != other:
                other_parent = _get(data, other[:-1])
                parent[last], other_parent[other[-1]] = other_parent[other[-1]], value
    return data
