"""Shared fixtures: the shipped scenarios, loaded from their files."""

from __future__ import annotations

from pathlib import Path

import pytest

from stmpc.experiments.scenario import Scenario
from stmpc.experiments.scenario_file import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="session")
def drone() -> Scenario:
    """The drone case study (DESIGN.md §4) from ``scenarios/drone.toml``."""
    return load_scenario(SCENARIOS / "drone.toml")


@pytest.fixture(scope="session")
def planar() -> Scenario:
    """The planar double integrator (4 states, 2 inputs) from ``scenarios/planar.toml``."""
    return load_scenario(SCENARIOS / "planar.toml")
