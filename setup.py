"""Build hook: ship the top-level ``scenarios/*.toml`` inside the package as ``stmpc/scenarios``.

The scenario files live once, in ``scenarios/`` at the root of the source tree (where the
README's commands and the tests read them); every build of a wheel copies them into
``stmpc/scenarios/`` so that an installed ``stmpc`` loads them by name (``stmpc run drone``,
:func:`stmpc.scenarios.load`). Everything else is configured in ``pyproject.toml``.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

SOURCE = Path(__file__).resolve().parent / "scenarios"


class BuildWithScenarios(build_py):
    """``build_py`` that also copies ``scenarios/*.toml`` to ``<build>/stmpc/scenarios/``."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads them from the source tree
        target = Path(self.build_lib) / "stmpc" / "scenarios"
        self.mkpath(str(target))
        for path in sorted(SOURCE.glob("*.toml")):
            self.copy_file(str(path), str(target / path.name))


setup(cmdclass={"build_py": BuildWithScenarios})
