"""One command-line vocabulary: the same option for the same thing on every command, JSON
output on run, a closed pipe is not an error, help that fits a screen."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from stmpc.cli import EXIT_OK, build_parser, main

DRONE = str(Path(__file__).resolve().parents[2] / "scenarios" / "drone.toml")
COMMANDS = ("check", "plan", "run", "plot", "sweep")


def _options(command: str) -> dict[str, object]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    return {opt: action for action in sub._actions for opt in action.option_strings}


@pytest.mark.parametrize("option", ["--T-max", "--mode", "--progress", "--K", "--runs",
                                    "--seed", "--disturbance", "--backend", "--cache-dir"])
def test_run_and_sweep_share_their_options(option):
    assert option in _options("run") and option in _options("sweep")


def test_progress_is_a_switch_on_both():
    for command in ("run", "sweep"):
        assert "--no-progress" in _options(command)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_fits_a_screen(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) <= 60, f"stmpc {command} --help has {len(lines)} lines"
    assert max(map(len, lines)) <= 100


def test_run_json_prints_the_summary(capsys, tmp_path):
    code = main(["run", DRONE, "--runs", "2", "--mode", "periodic", "--json", "--no-progress",
                 "--cache-dir", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    assert code == EXIT_OK
    assert doc["controller"]["mode"] == "periodic" and doc["summary"]["runs"] == 2
    assert doc["summary"]["samples_per_run"] == 20 and "runs" not in doc


def test_a_closed_pipe_exits_quietly_with_status_0(tmp_path):
    env = {**os.environ, "STMPC_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run(
        f"{sys.executable} -m stmpc plan {DRONE} --json | head -c 10 > /dev/null; "
        "echo ${PIPESTATUS[0]}",
        shell=True, executable="/bin/bash", capture_output=True, text=True, env=env,
        timeout=120,
    )
    assert proc.stdout.strip() == "0", proc.stderr
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr
