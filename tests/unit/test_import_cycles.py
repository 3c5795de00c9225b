"""No import circles among the project's modules (``shared``, ``services``, ``bench``).

The imports are read with :mod:`ast`, nothing is imported. The rule: **every** import statement
counts, wherever it stands — at module level, inside a function (a lazy import is still a
dependency, and still a circle when it runs), and under ``if TYPE_CHECKING:``. The last never
runs, but a circle through it still ties the modules together: neither can be type-checked,
read or moved without the other, which is what the rule is for (issue 18 counted two such
circles). ``from pkg import name`` depends on ``pkg.name`` when that is a module, else on the
package's ``__init__``; a module's implicit import of its parent packages is not counted (Python
runs the package first by design).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("shared", "services", "bench")


def project_modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted module name → file, for every module of :data:`PACKAGES` under ``root``."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


#: What holds statements besides statements themselves: a try's handlers, a match's cases.
_BLOCKS = (ast.stmt, ast.excepthandler, ast.match_case)


def _statements(tree: ast.Module) -> Iterator[ast.stmt]:
    """Every statement in ``tree``, at any depth: in a function, a class, an ``if``, a loop, a
    ``with``, a ``try``'s body and handlers, a ``match``'s cases. An import is a statement, so
    no expression can hold one and expressions are not entered (most of a tree's nodes: walking
    them cost ~1 s over the project)."""
    todo: list[ast.AST] = [tree]
    while todo:
        node = todo.pop()
        for _, value in ast.iter_fields(node):
            if isinstance(value, list):
                blocks = [item for item in value if isinstance(item, _BLOCKS)]
                todo.extend(blocks)
                yield from (item for item in blocks if isinstance(item, ast.stmt))


def _imports(tree: ast.Module, package: str, modules: dict[str, Path]) -> set[str]:
    """The project modules an import statement anywhere in ``tree`` names, relative ones resolved
    against ``package`` (the importer's package)."""
    found: set[str] = set()
    for node in _statements(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                parts = package.split(".")
                module = ".".join(
                    parts[: len(parts) - (node.level - 1)] + ([module] * bool(module))
                )
            for alias in node.names:
                submodule = f"{module}.{alias.name}"
                found.add(submodule if submodule in modules else module)
    return found & set(modules)


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Module → the project modules it imports (see the module docstring for the rule)."""
    graph = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        graph[name] = _imports(tree, package, modules) - {name}
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """The groups of two or more modules that all reach each other by imports (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[set[str]] = []

    def visit(start: str) -> None:
        # Iterative, so that a long import chain cannot reach Python's recursion limit.
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, successors = work[-1]
            advanced = False
            for nxt in successors:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph[nxt]))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                group: set[str] = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    group.add(member)
                    if member == node:
                        break
                if len(group) > 1:
                    groups.append(group)

    for module in sorted(graph):
        if module not in index:
            visit(module)
    return groups


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle (``[a, b, …, a]``) per strongly connected group of modules."""
    return [_circle_in(group, graph) for group in strongly_connected(graph)]


def _circle_in(group: set[str], graph: dict[str, set[str]]) -> list[str]:
    """A shortest circle through the first module of ``group`` (breadth first, inside it)."""
    start = min(group)
    came_from: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for nxt in sorted(graph[node] & group):
                if nxt == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(came_from[path[-1]])
                    return [start, *reversed(path[:-1]), start]
                if nxt not in came_from:
                    came_from[nxt] = node
                    following.append(nxt)
        frontier = following
    raise AssertionError(f"no circle in {sorted(group)}")  # a strongly connected group has one


def test_no_module_imports_itself_round_a_loop() -> None:
    found = cycles(import_graph(project_modules()))
    assert not found, "import circles:\n" + "\n".join(" -> ".join(c) for c in found)


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


@pytest.mark.parametrize(
    ("files", "circle"),
    [
        # a direct pair, through a relative import and an absolute one
        (
            {"shared/__init__.py": "", "shared/a.py": "from . import b\n",
             "shared/b.py": "import shared.a\n"},
            ["shared.a", "shared.b", "shared.a"],
        ),
        # a loop of three, closed by an import inside a function
        (
            {"shared/__init__.py": "", "shared/p/__init__.py": "",
             "shared/p/a.py": "from .b import X\n", "shared/p/b.py": "from shared.p.c import Y\n",
             "shared/p/c.py": "def f():\n    from ..p import a\n"},
            ["shared.p.a", "shared.p.b", "shared.p.c", "shared.p.a"],
        ),
        # a circle closed only under TYPE_CHECKING counts too
        (
            {"services/__init__.py": "", "services/x.py": "import services.y\n",
             "services/y.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                              "    from .x import Thing\n"},
            ["services.x", "services.y", "services.x"],
        ),
        # imports deep in blocks: a handler in a with in a method, and a match case
        (
            {"shared/__init__.py": "",
             "shared/a.py": "class A:\n    def f(self):\n        with open('f'):\n"
                            "            try:\n                pass\n"
                            "            except ImportError:\n                from . import b\n",
             "shared/b.py": "match 1:\n    case 1:\n        import shared.a\n"},
            ["shared.a", "shared.b", "shared.a"],
        ),
    ],
    ids=["pair", "loop-of-three", "type-checking", "nested-blocks"],
)  # fmt: skip
def test_the_finder_finds_circles(files: dict[str, str], circle: list[str], tmp_path: Path) -> None:
    _write(tmp_path, files)
    assert cycles(import_graph(project_modules(tmp_path))) == [circle]


def test_the_finder_accepts_a_tree_without_circles(tmp_path: Path) -> None:
    _write(tmp_path, {
        "shared/__init__.py": "from .a import A\n", "shared/a.py": "from .b import B\n",
        "shared/b.py": "import numpy\nfrom shared import c\n", "shared/c.py": "",
    })  # fmt: skip
    graph = import_graph(project_modules(tmp_path))
    assert graph["shared.b"] == {"shared.c"}
    assert cycles(graph) == []
