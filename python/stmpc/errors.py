"""The project's own error types.

Every error a user can cause (a bad task text, a bad scenario file, an impossible setting) is
raised as a subclass of :class:`StmpcError` with a message that names the position or the key.
"""

from __future__ import annotations


class StmpcError(Exception):
    """Base class of every error stmpc raises on purpose."""


class SpecError(StmpcError):
    """A task text or task object outside the supported STL fragment (DESIGN.md §1).

    ``position`` is the 0-based character offset in ``text`` where the problem was found
    (``None`` for objects built in Python).
    """

    def __init__(self, reason: str, text: str | None = None, position: int | None = None):
        self.reason = reason
        self.text = text
        self.position = position
        if text is not None and position is not None:
            caret = " " * position + "^"
            message = f"{reason} (at position {position})\n  {text}\n  {caret}"
        else:
            message = reason
        super().__init__(message)


class ScenarioError(StmpcError):
    """A scenario file or scenario object that is malformed; ``key`` names the offending entry."""

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


class SolverError(StmpcError):
    """An external solver failed in a way that is not an answer (crash, numerical trouble)."""
