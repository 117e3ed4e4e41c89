"""Failures of set operations outside the backend, read the safe way and recorded (DESIGN.md §3.9).

The set backend (:class:`~stmpc.reach.safe_backend.SafeBackend`) guards the operations of the
trigger procedure and the beliefs. The feasible-set recursion, the robust first step and the
inward view of the sets call :mod:`stmpc.geometry.ops` directly; each of those calls goes
through :meth:`FaultLog.guard` with the reading that keeps the sets *inner*:

=========================  ==================================================================
failing operation          reading
=========================  ==================================================================
robust pre-image           no pre-image (the member contributes nothing: a smaller set)
size reduction             the exact pre-image is kept (it is sound, only larger in rows)
interior test              no interior (the candidate is dropped: a smaller set)
redundancy removal         the unreduced polytope is kept (the same set)
containment (pruning)      not contained (both kept: the same union)
bounding box               unknown box ``(−∞, +∞)`` (only orders or pre-filters members)
``S ⊖ W`` of a target      the target is dropped (fewer targets for the robust first step)
deepest-step LP            the member is skipped (a smaller choice of inputs)
=========================  ==================================================================

Every reading can only shrink the sets or the choices the controller has, never enlarge them,
so the guarantee of DESIGN.md §3.7 is kept; an exception never reaches the user.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

Value = TypeVar("Value")


def describe(exc: BaseException) -> str:
    """``"Type: first line of the message"`` (at most 160 characters of it)."""
    text = str(exc).strip().splitlines()
    first = text[0][:160] if text else ""
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


class FaultLog:
    """The fallbacks taken, as ``"operation: error; reading"`` lines, until drained."""

    def __init__(self) -> None:
        self.entries: list[str] = []

    def guard(self, operation: str, reading: str, call: Callable[[], Value],
              fallback: Callable[[], Value]) -> Value:
        """``call()``, or ``fallback()`` (and an entry) when it raises any ``Exception``."""
        try:
            return call()
        except Exception as exc:  # noqa: BLE001 - every failure is read the safe way
            self.entries.append(f"{operation}: {describe(exc)}; {reading}")
            return fallback()

    def drain(self) -> list[str]:
        """The entries since the last call (and forget them)."""
        out, self.entries = self.entries, []
        return out
