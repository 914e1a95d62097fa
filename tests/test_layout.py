"""The package's layout: no import cycles, and a mechanics core on numpy and scipy alone.

Every module's imports are read from its source with :mod:`ast`, function-local ones
included, so an import deferred into a function (to keep ``tactile --help`` light) still
counts as a dependency.
"""

from __future__ import annotations

import ast
import itertools
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "tactile"

#: What the mechanics core may import besides the standard library.
MECHANICS_ALLOWED = ("numpy", "scipy", "tactile.mechanics", "tactile.errors")
#: The one module of the core that may import numba, within a function (on first use).
KERNELS = "tactile/mechanics/kernels.py"


def _module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, pathlib.Path]:
    """Every module of the package by dotted name (a package by its own name)."""
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: pathlib.Path, *, type_checking: bool) -> list[tuple[str, list[str], int]]:
    """``(module, names, line)`` of every import in the file, absolute, at any depth.

    ``names`` are the names a ``from`` import takes (empty for ``import x``). The blocks
    under ``if TYPE_CHECKING:`` are read only if ``type_checking``: they never run.
    """
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: list[tuple[str, list[str], int]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test) and not type_checking:
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            out.extend((alias.name, [], node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                module = ".".join([*base, module] if module else base)
            out.append((module, [alias.name for alias in node.names], node.lineno))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
    return out


def _graph() -> dict[str, dict[str, int]]:
    """Module -> the package modules it imports at run time, with the line of each."""
    modules = _modules()
    graph: dict[str, dict[str, int]] = {}
    for name, path in modules.items():
        edges: dict[str, int] = {}
        for module, names, line in _imports(path, type_checking=False):
            targets = [f"{module}.{n}" for n in names if f"{module}.{n}" in modules]
            if len(targets) < len(names) or not names:  # names that are not submodules
                targets.append(module)
            for target in targets:
                while target and target not in modules:  # ``import a.b.c`` of a package
                    target = target.rpartition(".")[0]
                if target and target != name:
                    edges.setdefault(target, line)
        graph[name] = edges
    return graph


def _cycle(graph: dict[str, dict[str, int]]) -> list[str] | None:
    """One import cycle (``[a, b, ..., a]``), or ``None``."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in graph.get(node, {}):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_package_has_no_import_cycle():
    graph = _graph()
    assert "tactile.mechanics.contact" in graph and graph["tactile.cli"]  # the graph is read
    cycle = _cycle(graph)
    if cycle:
        steps = [f"{a} (line {graph[a][b]}) -> {b}" for a, b in itertools.pairwise(cycle)]
        pytest.fail("import cycle: " + "; ".join(steps))


def test_the_cycle_check_finds_a_cycle():
    """The checker itself: a cycle through three modules is found and reported in order."""
    graph = {"a": {"b": 1}, "b": {"c": 2}, "c": {"a": 3}, "d": {"a": 4}}
    assert _cycle(graph) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b": 1}, "b": {}}) is None


def _allowed_in_mechanics(module: str) -> bool:
    top = module.partition(".")[0]
    if top in sys.stdlib_module_names:
        return True
    return any(module == a or module.startswith(a + ".") for a in MECHANICS_ALLOWED)


def test_the_mechanics_core_imports_only_the_standard_library_numpy_and_scipy():
    """Anything under ``tactile.mechanics`` imports the standard library, numpy, scipy,
    ``tactile.mechanics`` and ``tactile.errors`` (its typed input errors) and nothing
    else, type-only imports included; numba only in :data:`KERNELS`, on first use."""
    paths = sorted((PACKAGE / "mechanics").rglob("*.py"))
    assert len(paths) > 5
    offending = [
        f"{p.relative_to(ROOT)}:{line}: {module}"
        for p in paths
        for module, _, line in _imports(p, type_checking=True)
        if not _allowed_in_mechanics(module)
        and not (module == "numba" and p.relative_to(ROOT).as_posix() == KERNELS)
    ]
    assert not offending, "the mechanics core imports " + ", ".join(offending)
    top_level = ast.parse((ROOT / KERNELS).read_text(encoding="utf-8")).body
    assert not [n for n in top_level if isinstance(n, ast.Import | ast.ImportFrom)
                and any(a.name.startswith("numba") for a in n.names)]  # fmt: skip
