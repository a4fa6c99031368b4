"""The package's layout (issue 26): folders by concern, no import cycle between them, short modules.

A node of the import graph is a subpackage (``tosd_track.regions``: all its modules together) or
a module at the package root (``tosd_track.errors``); every import counts, function-level and
``TYPE_CHECKING`` ones included, since a cycle hidden in a function is still a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "tosd_track"
MAX_ROOT_MODULES = 8
MAX_MODULE_LINES = 500


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of the ``tosd_track`` modules (or attributes) that ``path`` imports."""
    mod = _module(path)
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if node.module is None:
                found.update(f"{target}.{a.name}" for a in node.names)
            else:
                found.add(target)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {f for f in found if f == "tosd_track" or f.startswith("tosd_track.")}


def _node(name: str) -> str:
    """The graph node of a module or attribute name: its subpackage, or the root module."""
    parts = name.split(".")
    if len(parts) == 1:
        return name
    if parts[1] == "peers":  # the repository's trackers/ folder, installed as tosd_track.peers
        return "tosd_track.peers"
    sub = PKG / parts[1]
    if sub.is_dir():
        return f"tosd_track.{parts[1]}"
    if (PKG / f"{parts[1]}.py").exists():
        return f"tosd_track.{parts[1]}"
    return "tosd_track"  # an attribute of the package itself (``from .. import __version__``)


def package_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for path in sorted(PKG.rglob("*.py")):
        src = _node(_module(path))
        for target in _imports(path):
            dst = _node(target)
            if dst != src:
                graph.setdefault(src, set()).add(dst)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph as a list of nodes (first == last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return [*stack[stack.index(m) :], m]
            if m not in state and (c := visit(m)):
                return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (c := visit(n)):
            return c
    return None


def test_no_import_cycle_between_packages() -> None:
    cycle = find_cycle(package_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_cycle_finder_finds_a_hidden_cycle() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}}) is None


def test_root_holds_few_modules() -> None:
    root = sorted(p.name for p in PKG.glob("*.py"))
    assert len(root) <= MAX_ROOT_MODULES, root


@pytest.mark.parametrize("path", sorted(PKG.rglob("*.py")), ids=lambda p: _module(p))
def test_module_is_short(path: Path) -> None:
    lines = len(path.read_text().splitlines())
    assert lines <= MAX_MODULE_LINES, f"{_module(path)}: {lines} lines"
