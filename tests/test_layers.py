"""The floors of the house hold: imports only go down, and no module imports itself round.

Ground: the problem's data, physics, decoder, verifier and greedy dispatch (``easdst`` minus
the application modules). Middle: ``formulation``, ``heuristics``, ``navigation`` (each reads
only the ground, and its own package). Top: the application (``easdst.cli``, ``easdst.bench``,
the registry ``easdst.solvers``). README's "Layout" says the same in words.

Every ``import`` and ``from ... import`` in the source, at module level or inside a function,
is read with :mod:`ast` (except under ``if TYPE_CHECKING:``, which never runs); ``test_layer_checker_flags_an_upward_import`` feeds the checker a
made-up upward import so that a checker that flags nothing cannot pass.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("easdst", "formulation", "heuristics", "navigation")
TOP_PREFIXES = ("easdst.cli", "easdst.bench", "easdst.solvers")
MIDDLE = ("formulation", "heuristics", "navigation")
GROUND, MIDDLE_FLOOR, TOP = 0, 1, 2
FLOOR_NAMES = {GROUND: "ground", MIDDLE_FLOOR: "middle", TOP: "top"}


def _is(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def floor_of(module: str) -> int | None:
    """The floor of a project module (None for third-party and standard-library modules)."""
    if any(_is(module, p) for p in TOP_PREFIXES):
        return TOP
    if any(_is(module, p) for p in MIDDLE):
        return MIDDLE_FLOOR
    if _is(module, "easdst"):
        return GROUND
    return None


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")
    )


def _runtime_nodes(tree: ast.AST):
    """Every node except those under ``if TYPE_CHECKING:`` (annotations only, never run)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if _is_type_checking(node):
            stack.extend(getattr(node, "orelse", []))
            continue
        stack.extend(ast.iter_child_nodes(node))


def imports_of(source: str, module: str, is_package: bool) -> set[str]:
    """Every project module that ``source`` (the text of ``module``) imports."""
    found: set[str] = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in _runtime_nodes(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            # "from easdst import solvers" imports the module easdst.solvers
            found.update(f"{target}.{alias.name}" for alias in node.names)
    return {m for m in found if floor_of(m) is not None}


def source_modules() -> dict[str, Path]:
    return {
        module_name(path): path
        for package in PACKAGES
        for path in sorted((ROOT / package).rglob("*.py"))
    }


def import_graph(modules: dict[str, Path]) -> nx.DiGraph:
    graph = nx.DiGraph()
    for name, path in modules.items():
        graph.add_node(name)
        for target in imports_of(path.read_text(), name, path.name == "__init__.py"):
            # keep only modules that exist (drop "easdst.solvers.solve"-style attribute names)
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                graph.add_edge(name, target)
    return graph


def upward_imports(graph: nx.DiGraph) -> list[str]:
    """Edges that break the floors: ground -> middle/top, middle -> top, middle -> other middle
    packages are allowed only downwards (``heuristics`` and ``formulation`` read the ground)."""
    bad = []
    for src, dst in graph.edges:
        a, b = floor_of(src), floor_of(dst)
        assert a is not None and b is not None
        if b > a:
            bad.append(f"{src} ({FLOOR_NAMES[a]}) imports {dst} ({FLOOR_NAMES[b]})")
        elif a == b == MIDDLE_FLOOR and src.split(".")[0] != dst.split(".")[0]:
            bad.append(f"{src} imports {dst}: middle packages read only the ground")
    return sorted(bad)


def package_cycles(graph: nx.DiGraph) -> list[list[str]]:
    """Import cycles between modules (a package ``__init__`` re-exporting is not a cycle)."""
    reduced = nx.DiGraph(
        (a, b)
        for a, b in graph.edges
        if not (_is(a, b) or _is(b, a))  # a package and its own submodules
    )
    return [sorted(c) for c in nx.simple_cycles(reduced)]


@pytest.fixture(scope="module")
def graph() -> nx.DiGraph:
    return import_graph(source_modules())


def test_no_floor_imports_a_floor_above_it(graph: nx.DiGraph) -> None:
    assert upward_imports(graph) == []


def test_no_import_cycles_between_modules(graph: nx.DiGraph) -> None:
    assert package_cycles(graph) == []


def test_layer_checker_flags_an_upward_import() -> None:
    """The checker itself works: a made-up ground module importing the registry is flagged, and
    so is a made-up cycle."""
    graph = nx.DiGraph()
    for target in imports_of("from easdst import solvers\n", "easdst.decoder.fake", False):
        graph.add_edge("easdst.decoder.fake", target)
    assert any("easdst.decoder.fake (ground)" in line for line in upward_imports(graph))
    graph = nx.DiGraph([("heuristics.x", "formulation.cpsat")])
    assert upward_imports(graph)
    cyc = nx.DiGraph([("easdst.a", "easdst.b"), ("easdst.b", "easdst.a")])
    assert package_cycles(cyc) == [["easdst.a", "easdst.b"]]


def test_every_project_module_has_a_floor() -> None:
    assert all(floor_of(name) is not None for name in source_modules())
