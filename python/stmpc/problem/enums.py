"""The names of choices, each defined once: controller modes, disturbance models, Problem 1
solvers and set backends. Members are strings (``StrEnum``), so ``Mode.PERIODIC ==
"periodic"``; the tuples list the accepted spellings in order, for messages and argparse."""

from __future__ import annotations

from enum import StrEnum


class Mode(StrEnum):
    """How the controller observes: Algorithm 1, or a baseline."""

    SELF_TRIGGERED = "self_triggered"
    PERIODIC = "periodic"
    OPEN_LOOP = "open_loop"


class Disturbance(StrEnum):
    """How a simulated plant draws ``w_t`` from ``W`` (:mod:`stmpc.control.plant`)."""

    UNIFORM = "uniform"
    VERTEX = "vertex"
    ZERO = "zero"
    ADVERSARIAL = "adversarial"


class Solver(StrEnum):
    """Problem 1 solvers: ``auto`` (branch and bound for quadratic costs, else SCIP)."""

    AUTO = "auto"
    BNB = "bnb"
    SCIP = "scip"


class Backend(StrEnum):
    """Set backends for beliefs and checks."""

    PYTHON = "python"
    JULIA = "julia"


MODES: tuple[str, ...] = tuple(m.value for m in Mode)
DISTURBANCE_MODELS: tuple[str, ...] = tuple(d.value for d in Disturbance)
SOLVERS: tuple[str, ...] = tuple(s.value for s in Solver)
BACKENDS: tuple[str, ...] = tuple(b.value for b in Backend)
