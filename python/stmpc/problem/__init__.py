"""The problem: system, sets ``X``, ``U``, ``W``, task, cost and settings, built in Python.

:func:`Problem` validates exactly as the scenario-file loader does (it goes through
:func:`stmpc.io.scenario_file.scenario_from_dict`), so a problem written in Python and
the same problem written in TOML are equal and get the same error messages.
"""

from stmpc.problem.builder import L1, Box, Polytope, Problem, Quadratic

__all__ = ["L1", "Box", "Polytope", "Problem", "Quadratic"]
