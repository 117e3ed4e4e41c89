"""Packaged scenarios: found by name, the same as the files in scenarios/, listed by the CLI."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

import stmpc
from stmpc import scenarios
from stmpc.cli import main
from stmpc.errors import ScenarioError
from stmpc.io.scenario_file import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def test_every_top_level_scenario_is_packaged_by_its_file_name():
    files = sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml"))
    assert files and list(scenarios.names()) == files
    for name in files:
        assert scenarios.path(name).read_bytes() == (ROOT / "scenarios" / f"{name}.toml"
                                                     ).read_bytes()


def test_load_by_name_equals_the_file(drone):
    by_name = stmpc.load_problem("drone")
    assert by_name.name == "drone" and by_name.model_hash() == drone.model_hash()


def test_load_scenario_takes_a_name_where_no_file_exists(tmp_path, monkeypatch, drone):
    monkeypatch.chdir(tmp_path)
    assert load_scenario("drone").model_hash() == drone.model_hash()
    # a file of that name in the working folder wins over the packaged scenario
    (tmp_path / "drone").write_bytes((ROOT / "scenarios" / "planar.toml").read_bytes())
    assert load_scenario("drone").name == "planar"


def test_unknown_name_lists_the_packaged_scenarios(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError) as info:
        load_scenario("dron")
    assert info.value.key == "dron"
    assert "no such scenario file (nor a packaged scenario: " in info.value.reason
    assert all(name in info.value.reason for name in scenarios.names())
    with pytest.raises(ScenarioError, match="packaged: .*drone, planar"):
        scenarios.path("dron")
    with pytest.raises(ScenarioError) as info:  # a path with a folder is a file name only
        load_scenario("some/where.toml")
    assert info.value.reason == "no such scenario file"


def test_cli_lists_scenarios_and_runs_one_by_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["scenarios", "--paths"]) == 0
    out = capsys.readouterr().out.splitlines()
    at = next(i for i, line in enumerate(out) if line.startswith("drone "))
    assert "Vertical drone" in out[at]
    assert out[at + 1].strip() == str(scenarios.path("drone"))
    assert any(line.startswith("planar ") for line in out)
    assert main(["check", "drone"]) == 0
    assert "scenario   drone  (drone)" in capsys.readouterr().out
    assert main(["check", "nothing_here"]) == 2
    assert "nor a packaged scenario" in capsys.readouterr().err


def test_package_metadata_and_sdist_manifest():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]
    assert not any(c.startswith("License ::") for c in project["classifiers"])
    manifest = (ROOT / "MANIFEST.in").read_text().split()
    for folder in ("scenarios", "julia", "tests", "docs"):
        assert folder in manifest[manifest.index("graft"):], folder
    assert "Project.toml" in manifest
