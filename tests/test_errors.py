"""Error messages of the project's own error type stay readable for long or multi-line text."""

from __future__ import annotations

from stmpc.errors import SpecError


def test_short_text_is_shown_whole_with_a_caret():
    err = SpecError("bad", "F[0,8] (h >= 1)", 8)
    lines = str(err).splitlines()
    assert lines[1] == "  F[0,8] (h >= 1)" and lines[2] == "  " + " " * 8 + "^"


def test_long_text_is_cut_around_the_position():
    text = "a" * 10_000 + "X" + "b" * 10_000
    message = str(SpecError("bad", text, 10_000))
    assert len(message) < 300
    shown, caret = message.splitlines()[1:3]
    assert shown[caret.index("^")] == "X"
    assert shown.startswith("  …") and shown.endswith("…")


def test_multi_line_text_shows_the_offending_line():
    text = "F[0,8] (z >= 1) &\n  G[0,8] (q >= 1)"
    shown, caret = str(SpecError("bad", text, text.index("q"))).splitlines()[1:3]
    assert "\n" not in shown and shown[caret.index("^")] == "q"
