"""The package's imports (docs/architecture.md), drawn from the source with ast: every import,
at module level or inside a function, is an arrow between modules. No cycle between modules;
nothing below the front end imports the command line."""

from __future__ import annotations

import ast
from pathlib import Path

import telesar

ROOT = Path(telesar.__file__).parent
FRONT = ("telesar.cli", "telesar.commands")  # and telesar.__main__, `python -m telesar`


def _name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    """module -> the package's modules it imports (a from-import of a name: the module it
    names where that is one, else the module it is taken from)."""
    modules = {_name(f): f for f in ROOT.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                subs = [f"{node.module}.{a.name}" for a in node.names]
                targets = [t for t in subs if t in modules] or [node.module]
            else:
                continue
            graph[name] |= {t for t in targets if t in modules and t != name}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_cycle_between_modules():
    graph = _graph()
    assert len(graph) > 100 and sum(map(len, graph.values())) > 300  # the whole package
    assert _cycles(graph) == []


def test_no_cycle_between_the_first_level_parts():
    """The parts: telesar.hw, telesar.sim, ... (a top-level module a part of its own); the
    command line (telesar.cli, telesar.commands, __main__) sits on top and is left out."""
    part = lambda m: m.split(".")[1] if m.count(".") else None  # noqa: E731
    top = {"cli", "commands", "__main__"}
    parts: dict[str, set[str]] = {}
    for m, targets in _graph().items():
        a = part(m)
        if a is None or a in top:
            continue
        parts.setdefault(a, set())
        parts[a] |= {b for t in targets if (b := part(t)) not in (None, a) and b not in top}
    for targets in list(parts.values()):
        for b in targets:
            parts.setdefault(b, set())
    assert len(parts) > 20
    assert _cycles(parts) == []


def test_nothing_below_the_front_end_imports_the_command_line():
    front = lambda m: m in (FRONT[0], "telesar.__main__") or m.startswith(FRONT[1])  # noqa: E731
    wrong = sorted(f"{m} -> {t}" for m, targets in _graph().items() if not front(m)
                   for t in targets if front(t))  # fmt: skip
    assert wrong == []


def test_the_walk_sees_a_cycle_and_an_import_inside_a_function(tmp_path):
    """The checks above can fail: two modules that import each other, one from a function."""
    graph = {"a": {"b"}, "b": {"a"}, "c": {"a"}}
    assert _cycles(graph) == [["a", "b"]]
    tree = ast.parse("def f():\n    from telesar.sim import plant\n")
    imports = [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert [n.module for n in imports] == ["telesar.sim"]
