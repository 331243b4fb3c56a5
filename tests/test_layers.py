"""One-way layers: ``geometry`` never imports ``vibroacoustic``, and no import cycles.

The import graph is read from the source files with :mod:`ast` (nothing is imported):
every ``import`` / ``from ... import`` node, also inside functions, relative imports
resolved against the importing module's package. Imports under ``if TYPE_CHECKING:`` are
left out (they never run). A name imported from a package counts as an import of its
submodule when there is one (``from . import names`` -> ``geometry.names``), else of the
package itself.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("geometry", "vibroacoustic")


def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted module name to ``(file, is_package)`` for every module of :data:`PACKAGES`."""
    out: dict[str, tuple[Path, bool]] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            if is_package:
                parts = parts[:-1]
            out[".".join(parts)] = (path, is_package)
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _import_nodes(tree: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import node that can run: nested ones included, ``if TYPE_CHECKING:`` bodies
    (not their ``else``) left out."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def _imported_names(node: ast.Import | ast.ImportFrom, package: str,
                    modules: dict[str, tuple[Path, bool]]) -> list[str]:
    """Absolute dotted names ``node`` imports (a submodule where one is imported)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if node.level:
        base = package.split(".")
        base = base[: len(base) - (node.level - 1)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    out = []
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        out.append(sub if sub in modules else target)
    return out


def import_graph() -> dict[str, set[str]]:
    """Module to the modules of :data:`PACKAGES` it imports (itself excluded)."""
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, (path, is_package) in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        package = name if is_package else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in _import_nodes(tree):
            for target in _imported_names(node, package, modules):
                while target and target not in modules:  # a name inside a module
                    target = target.rpartition(".")[0]
                if target and target != name:
                    deps.add(target)
        graph[name] = deps
    return graph


def strongly_connected_components(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative; components with more than one module, sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return sorted(found)


def test_the_graph_reader_sees_relative_nested_and_type_checking_imports():
    """The reader itself, on known edges: a relative submodule import, a function-level
    import, and an ``if TYPE_CHECKING:`` import that must not count."""
    graph = import_graph()
    assert "geometry._validate" in graph["geometry.glider"]  # from . import _validate
    assert "geometry.glider" in graph["geometry.cache"]  # inside cached_glider_mesh
    assert "vibroacoustic.ring_stiffness" in graph["vibroacoustic.lumped.glider"]
    tree = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import a\n"
                     "else:\n    import b\ndef f():\n    import c\n")
    seen = [alias.name for node in _import_nodes(tree) if isinstance(node, ast.Import)
            for alias in node.names]
    assert sorted(seen) == ["b", "c"]
    toy = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}}
    assert strongly_connected_components(toy) == [["a", "b", "c"]]


def test_geometry_imports_nothing_from_vibroacoustic():
    """geometry names parts and builds meshes; materials and models live above it."""
    offenders = []
    for name, (path, is_package) in _modules().items():
        if not name.startswith("geometry"):
            continue
        package = name if is_package else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(), str(path))
        for node in _import_nodes(tree):
            for target in _imported_names(node, package, _modules()):
                if target == "vibroacoustic" or target.startswith("vibroacoustic."):
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {target}")
    assert offenders == []


def test_no_import_cycles():
    """No strongly connected component of more than one module among geometry and
    vibroacoustic (a cycle makes import order matter and layers meaningless)."""
    cycles = strongly_connected_components(import_graph())
    assert cycles == [], f"import cycles: {cycles}"

