"""mkdocs hooks of the docs site (``hooks:`` in ``mkdocs.yml``).

The docstrings use Sphinx's cross-reference roles (``:class:`SphereParams```), which
mkdocstrings leaves as text: ``:class:<code>SphereParams</code>``. This hook drops the role
and, as Sphinx does, shortens ``~package.module.Name`` to ``Name``, so the API reference
shows plain code.
"""

from __future__ import annotations

import re

ROLES = "class|func|mod|data|meth|attr|obj|exc|const"
ROLE = re.compile(rf":(?:py:)?(?:{ROLES}):<code>(~?)([^<]*)</code>")


def _code(match: re.Match) -> str:
    short, name = match.groups()
    return f"<code>{name.rsplit('.', 1)[-1] if short else name}</code>"


def on_page_content(html: str, **kwargs) -> str:
    """The page's HTML with Sphinx roles turned into plain code."""
    return ROLE.sub(_code, html)
