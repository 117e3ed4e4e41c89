"""The task language: text to :class:`~stmpc.spec.ast.Task` (DESIGN.md §1, paper eq. (2)).

Grammar (``!`` binds tighter than ``U``/``U'``, which bind tighter than ``&``, then ``|``)::

    formula   := conj (("|" | "||" | "or") conj)*
    conj      := until (("&" | "&&" | "and") until)*
    until     := unary (("U" | "U'" | "until") interval unary)*
    unary     := ("!" | "~" | "not") unary
               | ("F" | "G" | "eventually" | "always") interval unary
               | "(" formula ")" | "true" | "false" | predicate
    interval  := "[" INT "," INT "]"
    predicate := expr ("<=" | ">=") expr | expr "in" "[" expr "," expr "]"
    expr      := term (("+" | "-") term)*          term := factor (("*" | "/") factor)*
    factor    := ("-" | "+") factor | atom [("^" | "**") factor]
    atom      := NUMBER | STATE_NAME | "(" expr ")"

A predicate ``lhs <= rhs`` is ``μ = rhs − lhs ≥ 0``, ``lhs >= rhs`` is ``μ = lhs − rhs ≥ 0``,
with constants folded and coefficients not normalised; ``e in [lo, hi]`` is
``And((e >= lo, e <= hi))``; ``false`` is ``!true``. ``&`` and ``|`` are binary and
left-associative (``a & b & c`` is ``And((And((a, b)), c))``), as in
:mod:`stmpc.spec.builder`. ``Predicate.text`` is the source slice of the predicate (the
whole ``e in [lo, hi]`` for both halves of a range).

A task is a conjunction of temporal formulae, each applying one operator to state formulae.
Everything else is rejected with a :class:`~stmpc.errors.SpecError` carrying the 0-based
character position: strict ``<``/``>`` and ``==`` (predicates are closed, DESIGN.md §3.2),
non-linear terms, unknown state names, nested temporal operators (pointing at the inner one),
negated or disjoined temporal formulae, state formulae without a temporal operator at task
level, bad intervals, bounds past the horizon or past :data:`MAX_TIME`, non-finite numbers,
unbalanced parentheses, and text nested too deeply.

Limits. Parsing is linear in the length of the text. Nesting is bounded so that neither the
parser nor the code that walks the formula afterwards (regions, printing, hashing, pickling)
can exhaust Python's recursion limit: at most :data:`MAX_NESTING` levels of parentheses,
negations, signs and powers inside one another in the text, and at most :data:`MAX_DEPTH`
connectives (``!``, ``&``, ``|``) inside one another in a state formula (a chain
``a & b & c`` is two deep, as ``&`` is binary). Deeper text is a :class:`SpecError` "nested too
deeply" at the token where the limit is passed. Numbers are ASCII digits.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import NoReturn, TypeVar

from stmpc.errors import SpecError
from stmpc.spec.ast import (
    TRUE,
    Always,
    And,
    Eventually,
    Interval,
    Not,
    Or,
    StateFormula,
    Task,
    TemporalFormula,
    Until,
    UntilPrime,
)
from stmpc.spec.builder import (
    NON_FINITE_WORDS,
    RESERVED_WORDS,
    LinearExpr,
    check_state_names,
    predicate,
)

#: The largest time bound (and horizon) accepted: a million instants.
MAX_TIME = 1_000_000
#: Deepest nesting of parentheses, negations, signs and powers in the text.
MAX_NESTING = 120
#: Deepest nesting of connectives (``!``, ``&``, ``|``) in a parsed state formula.
MAX_DEPTH = 100

_TOKEN = re.compile(
    r"""(?P<space>\s+)
      | (?P<number>(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+)(?:[eE][+-]?[0-9]+)?)
      | (?P<name>[A-Za-z_][A-Za-z0-9_]*'?)
      | (?P<op><=|>=|==|!=|\*\*|&&|\|\||[-+*/^()\[\],!~&|<>=])""",
    re.VERBOSE,
)
_OR, _AND, _NOT = ("|", "||", "or"), ("&", "&&", "and"), ("!", "~", "not")
_UNARY_TEMPORAL = {"F": Eventually, "eventually": Eventually, "G": Always, "always": Always}
_BINARY_TEMPORAL = {"U": Until, "until": Until, "U'": UntilPrime}
_T = TypeVar("_T")
_CONTINUES_EXPR = {"+", "-", "*", "/", "^", "**", "<=", ">=", "<", ">", "==", "!=", "=", "in"}


@dataclass(frozen=True)
class _Token:
    kind: str  # "number", "name", "op" or "end"
    text: str
    pos: int

    @property
    def end(self) -> int:
        return self.pos + len(self.text)


@dataclass(frozen=True)
class _Node:
    """A parsed piece: a state formula, or (``temporal`` set) a tuple of temporal formulae.

    ``start`` is where it begins; ``temporal`` the position of its first temporal operator;
    ``depth`` the nesting of connectives in a state formula (0 for a predicate or ``true``).
    """

    value: StateFormula | tuple[TemporalFormula, ...]
    start: int
    temporal: int | None = None
    depth: int = 0


def _tokenize(text: str) -> list[_Token]:
    tokens, pos = [], 0
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None:
            raise SpecError(f"unexpected character {text[pos]!r}", text, pos)
        kind, value = match.lastgroup, match.group()
        if kind == "name" and value.endswith("'") and value != "U'":
            reason = "unexpected character \"'\" (only U' has a quote)"
            raise SpecError(reason, text, match.end() - 1)
        if kind != "space":
            tokens.append(_Token(kind, value, pos))
        pos = match.end()
    tokens.append(_Token("end", "", len(text)))
    return tokens


def _matches(tokens: list[_Token]) -> dict[int, int]:
    """``{index of "(": index of its ")"}`` for every closed parenthesis, in one pass."""
    pairs, stack = {}, []
    for k, tok in enumerate(tokens):
        if tok.kind == "op" and tok.text == "(":
            stack.append(k)
        elif tok.kind == "op" and tok.text == ")" and stack:
            pairs[stack.pop()] = k
    return pairs


class _Parser:
    """Recursive descent over the token list; one method per grammar rule."""

    def __init__(self, text: str, state_names: Sequence[str], horizon: int | None):
        if not isinstance(text, str):
            raise SpecError(f"expected the task as a string, got {type(text).__name__}")
        if not isinstance(state_names, (str, Iterable)):
            raise SpecError(
                f"state names must be a sequence of names, got {type(state_names).__name__}"
            )
        self.text = text
        self.names = check_state_names(state_names)
        self.horizon = horizon
        self.tokens = _tokenize(text)
        self.closing = _matches(self.tokens)
        self.i = 0
        self.prev_end = 0
        self.state_only = False  # parsing a state formula: no temporal operator at all
        self.body_depth = 0  # > 0 while parsing the operand of a temporal operator
        self.nesting = 0  # parentheses, negations, signs and powers currently open

    # ----------------------------------------------------------------- helpers
    def fail(self, reason: str, pos: int) -> NoReturn:
        raise SpecError(reason, self.text, pos)

    @property
    def tok(self) -> _Token:
        return self.tokens[self.i]

    def at(self, *words: str) -> bool:
        return self.tok.kind in ("op", "name") and self.tok.text in words

    def advance(self) -> _Token:
        tok = self.tokens[self.i]
        self.i += 1
        self.prev_end = tok.end
        return tok

    def expect(self, word: str, what: str) -> _Token:
        if not self.at(word):
            self.fail(f"expected {word!r} {what}, got {self.describe(self.tok)}", self.tok.pos)
        return self.advance()

    @staticmethod
    def describe(tok: _Token) -> str:
        return "the end of the input" if tok.kind == "end" else repr(tok.text)

    def matching(self, open_index: int) -> int:
        """Index of the ``)`` closing the ``(`` at ``open_index``; fails at the ``(`` if none."""
        close = self.closing.get(open_index)
        if close is None:
            self.fail("unbalanced parentheses: this '(' is never closed",
                      self.tokens[open_index].pos)
        return close

    def nested_call(self, rule: Callable[[], _T], pos: int) -> _T:
        """``rule()`` one nesting level deeper; fails at ``pos`` past :data:`MAX_NESTING`."""
        if self.nesting >= MAX_NESTING:
            self.fail(f"nested too deeply: more than {MAX_NESTING} levels of parentheses, "
                      "negations, signs or powers", pos)
        self.nesting += 1
        try:
            return rule()
        finally:
            self.nesting -= 1

    def deeper(self, depth: int, pos: int) -> int:
        """``depth + 1`` for a connective at ``pos``; fails past :data:`MAX_DEPTH`."""
        if depth >= MAX_DEPTH:
            self.fail(f"nested too deeply: more than {MAX_DEPTH} connectives (!, &, |) inside "
                      "one another (a chain a & b & c counts one per operator)", pos)
        return depth + 1

    def finish(self) -> None:
        tok = self.tok
        if tok.kind == "end":
            return
        if tok.text == ")":
            self.fail("unbalanced parentheses: this ')' has no matching '('", tok.pos)
        self.fail(f"unexpected {tok.text!r} after the end of the formula", tok.pos)

    # ----------------------------------------------------------------- entry points
    def task(self) -> Task:
        if self.tok.kind == "end":
            self.fail("empty task: expected a temporal formula such as F[0, 5] (x >= 1)", 0)
        node = self.formula()
        self.finish()
        if node.temporal is None:
            self.fail(
                "a task needs a temporal operator: this is a bare state formula "
                "(write e.g. G[0, 0] (...) to require it at instant 0)",
                node.start,
            )
        return Task(node.value, self.text)

    def state_formula(self) -> StateFormula:
        if self.tok.kind == "end":
            self.fail("empty state formula", 0)
        self.state_only = True
        node = self.formula()
        self.finish()
        return node.value

    # ----------------------------------------------------------------- formulae
    def formula(self) -> _Node:
        nodes, ops = [self.conj()], []
        depth = nodes[0].depth
        while self.at(*_OR):
            ops.append(self.advance().pos)
            nodes.append(self.conj())
            depth = self.deeper(max(depth, nodes[-1].depth), ops[-1])  # fail early
        if len(nodes) == 1:
            return nodes[0]
        for k, node in enumerate(nodes):
            if node.temporal is not None:
                self.fail(
                    "outside the fragment: a disjunction of temporal formulae "
                    "(a task is a conjunction of temporal formulae)",
                    ops[max(k - 1, 0)],
                )
        value = nodes[0].value
        for node in nodes[1:]:
            value = Or((value, node.value))
        return _Node(value, nodes[0].start, depth=depth)

    def conj(self) -> _Node:
        nodes = [self.until()]
        depth = nodes[0].depth
        while self.at(*_AND):
            pos = self.advance().pos
            nodes.append(self.until())
            if all(node.temporal is None for node in nodes[-2:]):  # a chain of state formulae
                depth = self.deeper(max(depth, nodes[-1].depth), pos)  # fail early
        if len(nodes) == 1:
            return nodes[0]
        if all(node.temporal is None for node in nodes):
            value = nodes[0].value
            for node in nodes[1:]:
                value = And((value, node.value))
            return _Node(value, nodes[0].start, depth=depth)
        for node in nodes:
            if node.temporal is None:
                self.fail(
                    "outside the fragment: this state formula has no temporal operator, and "
                    "every part of a task needs one (F, G, U or U')",
                    node.start,
                )
        parts = tuple(part for node in nodes for part in node.value)
        return _Node(parts, nodes[0].start, nodes[0].temporal)

    def until(self) -> _Node:
        left = self.unary()
        while self.at(*_BINARY_TEMPORAL):
            op = self.temporal_operator()
            interval = self.interval(op)
            if left.temporal is not None:  # "(F[0,1] a) U[0,2] b"; the right side is a body
                self.nested(left.temporal)
            right = self.body()
            node = _BINARY_TEMPORAL[op.text](interval, left.value, right.value)
            left = _Node((node,), left.start, op.pos)
        return left

    def nested(self, pos: int) -> NoReturn:
        self.fail("outside the fragment: temporal operators cannot be nested", pos)

    def temporal_operator(self) -> _Token:
        """Consume F, G, U or U', failing where none is allowed."""
        if self.state_only:
            self.fail("a state formula cannot contain temporal operators", self.tok.pos)
        if self.body_depth:
            self.nested(self.tok.pos)
        return self.advance()

    def body(self) -> _Node:
        """The operand of a temporal operator (any temporal operator in it is nested)."""
        self.body_depth += 1
        try:
            return self.unary()
        finally:
            self.body_depth -= 1

    def unary(self) -> _Node:
        tok = self.tok
        if self.at(*_NOT):
            self.advance()
            operand = self.nested_call(self.unary, tok.pos)
            if operand.temporal is not None:
                self.fail("outside the fragment: a temporal formula cannot be negated", tok.pos)
            return _Node(Not(operand.value), tok.pos, depth=self.deeper(operand.depth, tok.pos))
        if self.at(*_UNARY_TEMPORAL):
            self.temporal_operator()
            interval = self.interval(tok)
            body = self.body()  # a temporal operator in it fails at once, as nested
            return _Node((_UNARY_TEMPORAL[tok.text](interval, body.value),), tok.pos, tok.pos)
        return self.primary()

    def primary(self) -> _Node:
        tok = self.tok
        if self.at("("):
            after = self.tokens[self.matching(self.i) + 1]
            if after.kind in ("op", "name") and after.text in _CONTINUES_EXPR:
                return self.predicate_node()  # "(z - 1) <= 3"
            self.advance()
            inner = self.nested_call(self.formula, tok.pos)
            if not self.at(")"):
                self.fail(f"unexpected {self.describe(self.tok)} inside parentheses", self.tok.pos)
            self.advance()
            return _Node(inner.value, tok.pos, inner.temporal, inner.depth)
        if self.at("true", "false"):
            self.advance()
            if tok.text == "true":
                return _Node(TRUE, tok.pos)
            return _Node(Not(TRUE), tok.pos, depth=1)
        if self.at(")"):
            self.fail("unbalanced parentheses: this ')' has no matching '('", tok.pos)
        if tok.kind in ("number", "name") or self.at("-", "+"):
            return self.predicate_node()
        self.fail(f"expected a formula, got {self.describe(tok)}", tok.pos)

    def predicate_node(self) -> _Node:
        """A predicate (depth 0) or a range ``e in [lo, hi]`` (a conjunction, depth 1)."""
        start = self.tok.pos
        value = self.predicate()
        return _Node(value, start, depth=int(isinstance(value, And)))

    def interval(self, op: _Token) -> Interval:
        opening = self.expect("[", f"(the time interval of {op.text})")
        a = self.time_bound()
        self.expect(",", "between the two time bounds")
        b_tok = self.tok
        b = self.time_bound()
        self.expect("]", "to close the time interval")
        if b < a:
            self.fail(f"empty interval [{a}, {b}]: the lower bound exceeds the upper", opening.pos)
        if self.horizon is not None and b > self.horizon:
            self.fail(f"time bound {b} is past the horizon T = {self.horizon}", b_tok.pos)
        return Interval(a, b)

    def time_bound(self) -> int:
        tok = self.tok
        if self.at("-"):
            self.fail("a time bound must be a non-negative integer, got a negative number", tok.pos)
        if tok.kind != "number" or not tok.text.isdigit():
            self.fail(f"a time bound must be a non-negative integer, got {self.describe(tok)}",
                      tok.pos)
        digits = tok.text.lstrip("0") or "0"
        if len(digits) > len(str(MAX_TIME)) or int(digits) > MAX_TIME:
            self.fail(f"time bound {_shorten(digits)} is too large (at most {MAX_TIME})", tok.pos)
        self.advance()
        return int(digits)

    # ----------------------------------------------------------------- predicates
    def predicate(self) -> StateFormula:
        start = self.tok.pos
        lhs = self.expr()
        op = self.tok
        if self.at("in"):
            self.advance()
            opening = self.expect("[", "after 'in'")
            lo_tok, lo = self.tok, self.expr()
            self.expect(",", "between the bounds of the range")
            hi_tok, hi = self.tok, self.expr()
            self.expect("]", "to close the range")
            for tok, bound in ((lo_tok, lo), (hi_tok, hi)):
                if not bound.is_constant:
                    self.fail("the bounds of 'in [lo, hi]' must be numbers", tok.pos)
            if lo.const > hi.const:
                self.fail(
                    f"empty range [{lo.const:g}, {hi.const:g}]: the lower bound exceeds the upper",
                    opening.pos,
                )
            text = self.text[start : self.prev_end]
            low = self.make(lhs, ">=", lo, text, start)
            return And((low, self.make(lhs, "<=", hi, text, start)))
        if self.at("<=", ">="):
            self.advance()
            rhs = self.expr()
            if self.at("<=", ">=", "<", ">", "==", "!=", "="):
                self.fail("chained comparison: write 'e in [lo, hi]' or join two predicates with &",
                          self.tok.pos)
            return self.make(lhs, op.text, rhs, self.text[start : self.prev_end], start)
        if self.at("<", ">"):
            self.fail(f"strict comparison {op.text!r} is not supported: predicates are closed "
                      "(DESIGN.md §3.2); use <= or >=", op.pos)
        if self.at("==", "=", "!="):
            self.fail(f"{op.text!r} is not a predicate of the fragment; "
                      "write an equality as 'e in [c, c]'", op.pos)
        self.fail(f"expected a comparison (<=, >= or in) after the expression, "
                  f"got {self.describe(op)}", op.pos)

    def make(self, lhs: LinearExpr, op: str, rhs: LinearExpr, text: str, start: int):
        try:
            return predicate(lhs, op, rhs, text)
        except SpecError as err:
            self.fail(err.reason, start)

    def expr(self) -> LinearExpr:
        value = self.term()
        while self.at("+", "-"):
            op = self.advance()
            right = self.term()
            value = value + right if op.text == "+" else value - right
        return value

    def term(self) -> LinearExpr:
        start = self.tok.pos
        value = self.factor()
        while self.at("*", "/"):
            op = self.advance()
            right_start = self.tok.pos
            right = self.factor()
            if op.text == "*":
                if not value.is_constant and not right.is_constant:
                    self.fail("non-linear term: a product of states "
                              f"{self.text[start:self.prev_end]!r}", op.pos)
                value = value * right
            else:
                if not right.is_constant:
                    self.fail("non-linear term: division by a state", op.pos)
                if right.const == 0.0:
                    self.fail("division by zero", right_start)
                value = value / right
        return value

    def factor(self) -> LinearExpr:
        if self.at("-", "+"):
            sign = self.advance()
            value = self.nested_call(self.factor, sign.pos)
            return -value if sign.text == "-" else value
        base = self.atom()
        if self.at("^", "**"):
            op = self.advance()
            exponent = self.nested_call(self.factor, op.pos)
            if not base.is_constant or not exponent.is_constant:
                self.fail("non-linear term: a power of a state", op.pos)
            try:
                folded = math.pow(base.const, exponent.const)
            except (OverflowError, ValueError):
                self.fail("the constant power is not a finite real number", op.pos)
            return self.constant(folded, op.pos)
        return base

    def constant(self, value: float, pos: int) -> LinearExpr:
        if not math.isfinite(value):
            self.fail("non-finite number (numbers must be finite)", pos)
        return LinearExpr((0.0,) * len(self.names), value, self.names)

    def atom(self) -> LinearExpr:
        tok = self.tok
        if tok.kind == "number":
            self.advance()
            return self.constant(float(tok.text), tok.pos)
        if tok.kind == "name" and tok.text in self.names:
            self.advance()
            k = self.names.index(tok.text)
            unit = tuple(1.0 if j == k else 0.0 for j in range(len(self.names)))
            return LinearExpr(unit, 0.0, self.names)
        if tok.kind == "name" and tok.text.lower() in NON_FINITE_WORDS:
            self.fail(f"non-finite number {tok.text!r} (numbers must be finite)", tok.pos)
        if tok.kind == "name" and (tok.text in RESERVED_WORDS or tok.text == "U'"):
            self.fail(f"unexpected keyword {tok.text!r} inside a predicate", tok.pos)
        if tok.kind == "name":
            known = ", ".join(self.names) or "none"
            self.fail(f"unknown state name {tok.text!r} (known: {known})", tok.pos)
        if self.at("("):
            close = self.matching(self.i)
            self.advance()
            value = self.nested_call(self.expr, tok.pos)
            if self.i != close:
                self.fail(f"expected ')' to close the expression, got {self.describe(self.tok)}",
                          self.tok.pos)
            self.advance()
            return value
        if self.at(")"):
            self.fail("unbalanced parentheses: this ')' has no matching '('", tok.pos)
        self.fail(f"expected a number, a state name or '(', got {self.describe(tok)}", tok.pos)


def parse_task(text: str, state_names: Sequence[str], horizon: int | None = None) -> Task:
    """Parse a task ``Φ_1 ∧ … ∧ Φ_N`` over the named states (grammar in the module docstring).

    ``state_names`` gives the order of the predicate coefficients; with ``horizon`` (``T``),
    a time bound past ``T`` is an error. Raises :class:`~stmpc.errors.SpecError` with the
    position of the problem. The result's ``text`` is ``text``.
    """
    if horizon is not None and not _is_count(horizon):
        raise SpecError(f"the horizon must be a non-negative integer, got {_shown(horizon)}")
    return _Parser(text, state_names, horizon).task()


def _shorten(text: str, limit: int = 24) -> str:
    """``text``, or its start and its length when longer than ``limit`` characters."""
    return text if len(text) <= limit else f"{text[: limit // 2]}... ({len(text)} characters)"


def _shown(value: object) -> str:
    """A short ``repr`` (an integer of thousands of digits is not converted to text)."""
    if isinstance(value, int) and value.bit_length() > 64:
        sign = "-" if value < 0 else ""
        return f"{sign}an integer of about {int(value.bit_length() * math.log10(2))} digits"
    return _shorten(repr(value))


def _is_count(value: object) -> bool:
    """Whether ``value`` is a non-negative integer (an ``int``, or a float with no fraction)."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, numbers.Real)):
        return False
    if isinstance(value, numbers.Integral):
        return value >= 0
    return math.isfinite(value) and float(value).is_integer() and value >= 0


def parse_state_formula(text: str, state_names: Sequence[str]) -> StateFormula:
    """Parse a state formula (no temporal operator), e.g. ``"z in [12, 14] & vz >= 0"``."""
    return _Parser(text, state_names, None).state_formula()


__all__ = ["MAX_DEPTH", "MAX_NESTING", "MAX_TIME", "parse_state_formula", "parse_task"]
