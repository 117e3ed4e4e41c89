"""Scenario files: TOML in, a validated :class:`~stmpc.problem.scenario.Scenario` out.

The format and every check are in :mod:`stmpc.problem.validation`; this module reads the file
and reports I/O, encoding and TOML syntax errors on the file name.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from stmpc.errors import ScenarioError
from stmpc.problem.scenario import Scenario
from stmpc.problem.validation import scenario_from_dict, scenario_units

__all__ = ["load_problem", "load_scenario", "scenario_from_dict", "scenario_units"]


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate the scenario file at ``path`` (TOML, format in the module docstring).

    ``path`` may also be the name of a packaged scenario (``"drone"``, :mod:`stmpc.scenarios`),
    which is loaded when no file of that name exists. Raises :class:`ScenarioError` with ``key``
    the file name for an unreadable file or a TOML syntax error (the reason gives line and
    column), and the dotted key of the entry otherwise.
    """
    from stmpc import scenarios

    path = Path(path)
    if not path.exists() and scenarios.is_name(str(path)):
        path = scenarios.path(str(path))
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        hint = ""
        if len(path.parts) == 1 and path.suffix == "":
            hint = f" (nor a packaged scenario: {', '.join(scenarios.names()) or 'none'})"
        raise ScenarioError(str(path), "no such scenario file" + hint) from None
    except OSError as exc:
        raise ScenarioError(str(path), f"cannot read the file ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(str(path), f"not UTF-8 text (byte {exc.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), _toml_reason(str(exc))) from None
    except RecursionError:  # tomllib descends once per nested array or inline table
        raise ScenarioError(str(path), "TOML syntax error: arrays or tables nested too "
                            "deeply") from None
    except ValueError as exc:  # an integer literal of more than 4300 digits
        raise ScenarioError(str(path), f"TOML syntax error: {exc}".split(";")[0]) from None
    return scenario_from_dict(data, source=str(path))


def load_problem(path: str | Path) -> Scenario:
    """The problem (a :class:`~stmpc.problem.scenario.Scenario`) described by the scenario
    file at ``path``; the same as :func:`load_scenario`."""
    return load_scenario(path)


# --------------------------------------------------------------------------- formatting
_TOML_POSITION = re.compile(r"^(?P<msg>.*?)\s*\(at line (?P<line>\d+), column (?P<col>\d+)\)$")


def _toml_reason(message: str) -> str:
    match = _TOML_POSITION.match(message)
    if match:
        return (f"TOML syntax error at line {match['line']}, column {match['col']}: "
                f"{match['msg']}")
    suffix = " (at end of document)"
    if message.endswith(suffix):
        return f"TOML syntax error at the end of the file: {message[: -len(suffix)]}"
    return f"TOML syntax error: {message}"
