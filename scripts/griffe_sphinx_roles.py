"""Griffe extension for the docs build: Sphinx cross-reference roles as inline code.

The docstrings are numpydoc and use Sphinx roles (``:func:`~niasa.identify.fit_dahl```), which
mkdocstrings would print literally. This rewrites them, in the docs build only, to inline code
(`` `fit_dahl` ``; without ``~`` the full dotted name), leaving the docstrings as they are for
``help()`` and IDEs. Loaded by ``mkdocs.yml`` (mkdocstrings' ``extensions`` option).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")


def _as_code(match: re.Match[str]) -> str:
    short, target = match.group(1), match.group(2).strip()
    if "<" in target and target.endswith(">"):  # :func:`title <target>`
        target = target.split("<", 1)[0].strip()
    elif short:
        target = target.rsplit(".", 1)[-1]
    return f"`{target}`"


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles in every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None and ":`" in obj.docstring.value:
            obj.docstring.value = ROLE.sub(_as_code, obj.docstring.value)
