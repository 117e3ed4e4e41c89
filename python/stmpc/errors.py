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
            shown, offset = _window(text, position)
            caret = " " * offset + "^"
            message = f"{reason} (at position {position})\n  {shown}\n  {caret}"
        else:
            message = reason
        super().__init__(message)


def _window(text: str, position: int, width: int = 60) -> tuple[str, int]:
    """The line of ``text`` holding ``position``, cut to ``±width`` characters around it, and
    the offset of ``position`` in what is shown (long or multi-line inputs stay readable)."""
    position = max(0, min(position, len(text)))
    start = text.rfind("\n", 0, position) + 1
    end = text.find("\n", position)
    end = len(text) if end < 0 else end
    left, right = max(start, position - width), min(end, position + width)
    prefix = "…" if left > start else ""
    suffix = "…" if right < end else ""
    return prefix + text[left:right] + suffix, position - left + len(prefix)


class ScenarioError(StmpcError):
    """A scenario file or scenario object that is malformed; ``key`` names the offending entry."""

    def __init__(self, key: str, reason: str):
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


class SolverError(StmpcError):
    """An external solver failed in a way that is not an answer (crash, numerical trouble)."""
