"""Shared fixtures: the shipped scenarios, loaded from their files."""

from __future__ import annotations

from pathlib import Path

import pytest

from stmpc.io.scenario_file import load_scenario
from stmpc.problem.scenario import Scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="session")
def drone() -> Scenario:
    """The drone case study (DESIGN.md §4) from ``scenarios/drone.toml``."""
    return load_scenario(SCENARIOS / "drone.toml")


@pytest.fixture(scope="session")
def planar() -> Scenario:
    """The planar double integrator (4 states, 2 inputs) from ``scenarios/planar.toml``."""
    return load_scenario(SCENARIOS / "planar.toml")
