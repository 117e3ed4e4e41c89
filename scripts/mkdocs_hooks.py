"""MkDocs hook: Sphinx cross-reference roles in docstrings rendered as code.

The docstrings use Sphinx roles (``:class:`~stmpc.x.Y```, ``:func:`f```), which the API pages
(mkdocstrings) would otherwise show verbatim as ``:class:<code>~stmpc.x.Y</code>``. This hook
(``hooks:`` in ``mkdocs.yml``) drops the role and, as Sphinx does for a leading ``~``, keeps the
last component of the name only.
"""

from __future__ import annotations

import re

_ROLE = re.compile(
    r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj|const):<code>(~?)([^<]*)</code>"
)


def _replace(match: re.Match[str]) -> str:
    short, name = match.group(1), match.group(2)
    return f"<code>{name.rsplit('.', 1)[-1] if short else name}</code>"


def on_page_content(html: str, **_: object) -> str:
    """Rewrite every role in the page's HTML (MkDocs event)."""
    return _ROLE.sub(_replace, html)
