"""Griffe extension for the site: the docstrings' Sphinx roles as Markdown.

telesar's docstrings name other objects the Sphinx way (``:class:`ClosedLoop```,
``:func:`~telesar.viewer.replay.replay```, ``:mod:`telesar.sim.rollout```). mkdocstrings reads
Markdown, where a role would show as ``:class:`` before the code. Each role becomes a
cross-reference to the object's page when the name resolves, in its docstring's scope, to a public
object of telesar that the site renders (an alias: to its target), and inline code otherwise
(names outside telesar, private or inherited members). A cross-reference that the site does not
render fails ``mkdocs build --strict``, as a hand-written one does.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:class|func|meth|attr|data|mod|exc|obj|const):`(~?)([^`<>]+?)`")


def _lookup(package: griffe.Module, path: str) -> griffe.Object | None:
    if path == package.path:
        return package
    if not path.startswith(package.path + "."):
        return None
    try:
        found = package[path[len(package.path) + 1 :]]
        while isinstance(found, griffe.Alias):
            found = found.final_target
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    return found


def _rendered(obj: griffe.Object) -> bool:
    """Whether the site renders obj: public all the way up (telesar._core is public here)."""
    parts = obj.path.split(".")
    return not any(p.startswith("_") and p != "_core" for p in parts)


def _target(scope: griffe.Object, package: griffe.Module, name: str) -> str | None:
    first, _, rest = name.partition(".")
    candidates = [name]
    for where in (scope, *_parents(scope)):
        try:
            resolved = where.resolve(first)
        except (griffe.NameResolutionError, AttributeError):
            continue
        candidates.append(f"{resolved}.{rest}" if rest else resolved)
        break
    for candidate in candidates:
        found = _lookup(package, candidate)
        if found is not None and _rendered(found):
            return found.path
    return None


def _parents(obj: griffe.Object) -> list[griffe.Object]:
    out = []
    while obj.parent is not None:
        obj = obj.parent
        out.append(obj)
    return out


class SphinxRoles(griffe.Extension):
    """Rewrites every docstring of the package once it is loaded."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        for obj in _walk(pkg):
            if obj.docstring is None:
                continue

            def replace(match: re.Match[str], scope: griffe.Object = obj) -> str:
                short, name = match.group(1), match.group(2).strip()
                shown = name.rsplit(".", 1)[-1] if short else name
                target = _target(scope, pkg, name)
                return f"[`{shown}`][{target}]" if target else f"`{shown}`"

            obj.docstring.value = ROLE.sub(replace, obj.docstring.value)


def _walk(obj: griffe.Object):
    yield obj
    for member in obj.members.values():
        if not isinstance(member, griffe.Alias):
            yield from _walk(member)
