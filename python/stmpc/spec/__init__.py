"""The task layer: syntax tree, text parser and printer, Python builder, DNF regions and the
normal form with its index and remaining sets (DESIGN.md §1, paper §II)."""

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
    TemporalFormula,
    TrueFormula,
    Until,
    UntilPrime,
)
from stmpc.spec.builder import F, G, LinearExpr, StateSpace, U, U_prime, task
from stmpc.spec.normal_form import NormalForm, SubTask, normalize
from stmpc.spec.parser import parse_state_formula, parse_task
from stmpc.spec.printing import format_state_formula, format_task, without_text
from stmpc.spec.regions import Conjunction, Region, region_of

__all__ = [
    "TRUE", "Always", "And", "Conjunction", "Eventually", "F", "G", "Interval", "LinearExpr",
    "Not", "NormalForm", "Or", "Predicate", "Region", "StateFormula", "StateSpace", "SubTask",
    "Task", "TemporalFormula", "TrueFormula", "U", "U_prime", "Until", "UntilPrime",
    "format_state_formula", "format_task", "normalize", "parse_state_formula", "parse_task",
    "region_of", "task", "without_text",
]
