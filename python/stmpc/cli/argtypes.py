"""Argument types of the command line (``argparse`` ``type=`` callables), shared by every command.

Each one turns a string into a checked value or raises ``argparse.ArgumentTypeError`` with a
message that says what was expected, so argparse reports it as a usage error (exit code 2).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence


def number_at_least(low: float, *, strict: bool = False) -> Callable[[str], float]:
    """A finite float ``≥ low`` (``> low`` when ``strict``)."""
    relation = ">" if strict else ">="

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value) or value < low or (strict and value == low):
            raise argparse.ArgumentTypeError(
                f"expected a finite number {relation} {low:g}, got {text!r}")
        return value

    return parse


def integer_at_least(low: int) -> Callable[[str], int]:
    """A whole number ``≥ low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {low}, got {text!r}")
        return value

    return parse


def comma_list(item: Callable[[str], object], what: str) -> Callable[[str], list]:
    """A non-empty comma-separated list, each entry parsed by ``item`` (``what`` names it)."""

    def parse(text: str) -> list:
        parts = [p.strip() for p in text.split(",") if p.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"expected comma-separated {what}, got {text!r}")
        try:
            return [item(p) for p in parts]
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated {what}, got {text!r} ({exc})") from None

    return parse


def choice_list(allowed: Sequence[str]) -> Callable[[str], list]:
    """A non-empty comma-separated list of values from ``allowed``."""

    def item(text: str) -> str:
        if text not in allowed:
            raise argparse.ArgumentTypeError(f"{text!r} is not one of {', '.join(allowed)}")
        return text

    return comma_list(item, f"values from {', '.join(allowed)}")


nonnegative = number_at_least(0.0)
positive = number_at_least(0.0, strict=True)
nonnegative_int = integer_at_least(0)
positive_int = integer_at_least(1)
finite_vector = comma_list(number_at_least(-math.inf), "finite numbers")
