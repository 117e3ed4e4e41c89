"""Fixtures of the planning tests: the drone case study (DESIGN.md §4) built from the AST."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.geometry.polytope import HPolytope
from stmpc.problem.scenario import Scenario
from stmpc.problem.system import LinearSystem
from stmpc.spec.ast import Always, Eventually, Interval, Predicate, Task, UntilPrime
from stmpc.spec.ast import And as AndF


def z_in(lo: float, hi: float) -> AndF:
    """``z ∈ [lo, hi]`` over the drone state ``[z, v_z]``."""
    return AndF((Predicate((1.0, 0.0), lo, f"z >= {lo}"),
                 Predicate((-1.0, 0.0), -hi, f"z <= {hi}")))


def make_drone() -> Scenario:
    """The drone of DESIGN.md §4: ``F[0,8] A1 ∧ G[0,8] A2 ∧ A3_1 U'[12,20] A3_2``."""
    system = LinearSystem(np.array([[1.0, 0.5], [0.0, 1.0]]), np.array([[0.5], [1.0]]),
                          ("z", "vz"), ("u",))
    task = Task((
        Eventually(Interval(0, 8), z_in(12, 14)),
        Always(Interval(0, 8), z_in(5, 15)),
        UntilPrime(Interval(12, 20), z_in(13, 23), z_in(11, 15)),
    ))
    return Scenario(
        name="drone",
        system=system,
        X=HPolytope.box([0.0, -5.0], [100.0, 5.0]),
        U=HPolytope.box([-2.5], [2.5]),
        W=HPolytope.box([-0.05, -0.05], [0.05, 0.05]),
        x0=np.array([6.0, 0.0]),
        horizon=20,
        task=task,
    )


@pytest.fixture(scope="session")
def drone_scenario() -> Scenario:
    """The drone case study, shared by the planning tests (the object is immutable)."""
    return make_drone()
