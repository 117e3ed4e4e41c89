"""The scenarios shipped with stmpc, found by name (``stmpc run drone``, :func:`load`).

A packaged scenario is a TOML file ``<name>.toml`` (format: :mod:`stmpc.io.scenario_file`).
The files are kept once, in ``scenarios/`` at the root of the source tree; the build copies them
into this package (``setup.py``), so an installed wheel holds them here, while a source checkout
(an editable install, or ``PYTHONPATH=python``) reads them from ``scenarios/`` directly.

Names are looked up only where a scenario *file* is expected and none exists at that path:
``stmpc check drone`` loads the packaged drone unless a file called ``drone`` is in the working
folder (:func:`stmpc.io.scenario_file.load_scenario`).
"""

from __future__ import annotations

from pathlib import Path

from stmpc.errors import ScenarioError

_PACKAGED = Path(__file__).resolve().parent
_CHECKOUT = Path(__file__).resolve().parents[3] / "scenarios"


def folder() -> Path | None:
    """The folder the packaged scenarios are read from (``None`` when there is none)."""
    for candidate in (_PACKAGED, _CHECKOUT):
        if any(candidate.glob("*.toml")):
            return candidate
    return None


def names() -> tuple[str, ...]:
    """The names of the packaged scenarios, sorted (``("drone", "planar")``)."""
    where = folder()
    return () if where is None else tuple(sorted(p.stem for p in where.glob("*.toml")))


def is_name(text: str) -> bool:
    """Whether ``text`` is the name of a packaged scenario (a bare name, no folder or suffix)."""
    return text in names()


def path(name: str) -> Path:
    """The file of the packaged scenario ``name``; :class:`~stmpc.errors.ScenarioError` when
    there is no such scenario (the reason lists the packaged ones)."""
    if not is_name(name):
        known = ", ".join(names()) or "none"
        raise ScenarioError(name, f"no packaged scenario of that name (packaged: {known})")
    where = folder()
    assert where is not None
    return where / f"{name}.toml"


def describe() -> list[tuple[str, str, Path]]:
    """``(name, description, file)`` of every packaged scenario (``stmpc scenarios``)."""
    import tomllib

    out = []
    for name in names():
        file = path(name)
        try:
            data = tomllib.loads(file.read_text(encoding="utf-8"))
            description = str(data.get("description", ""))
        except (OSError, ValueError):
            description = "(unreadable)"
        out.append((name, description, file))
    return out


__all__ = ["describe", "folder", "is_name", "load", "names", "path"]
