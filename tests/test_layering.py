"""The package's shape: no import cycle, no module too long to read at once.

The import graph is read from the source (ast), every ``import`` counted,
also those inside functions (a lazy import is still an arrow between two
modules); only imports under ``if TYPE_CHECKING:`` are left out, since they
never run.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import servonet
import servonet.conf

SRC = Path(servonet.__file__).resolve().parent
MAX_LINES = 300
REASON = re.compile(r"^\s*Longer than 300 lines because \S", re.MULTILINE)


def _modules() -> dict[str, Path]:
    """Module name -> file for every module of the package (``servonet.conf`` included)."""
    found = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    found["servonet.conf"] = Path(servonet.conf.__file__)
    return found


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imported(tree: ast.Module, name: str, is_package: bool) -> set[str]:
    """Every module name an import statement of ``tree`` mentions (``from X import y`` gives X and X.y)."""
    names: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for branch in node.orelse:
                visit(branch)
            return
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".") if is_package else name.split(".")[:-1]
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
        for sub_node in ast.iter_child_nodes(node):
            visit(sub_node)

    visit(tree)
    return names


def import_graph() -> dict[str, set[str]]:
    """Servonet module -> the servonet modules it imports."""
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        targets = set()
        for imported in _imported(tree, name, path.name == "__init__.py"):
            while imported and imported not in modules:  # a name inside a module: the module
                imported = imported.rpartition(".")[0]
            if imported and imported != name:
                targets.add(imported)
        graph[name] = targets
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return found


def test_the_cycle_finder_sees_a_cycle_through_a_lazy_import():
    source = {"a": "import b\n", "b": "def f():\n    from c import x\n", "c": "from a import y\n", "d": "import a\n"}
    graph = {}
    for name, text in source.items():
        graph[name] = {m for m in _imported(ast.parse(text), name, False) if m in source}
    assert cycles(graph) == [["a", "b", "c"]]
    typing_only = {"a": "import b\n", "b": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import a\n"}
    graph = {n: {m for m in _imported(ast.parse(t), n, False) if m in typing_only} for n, t in typing_only.items()}
    assert cycles(graph) == []


def test_the_graph_holds_the_known_downward_arrows():
    graph = import_graph()
    assert {"servonet.sim.factories", "servonet.hardware.factories"} <= graph["servonet.rig"]
    assert "servonet.rig" not in graph["servonet.hardware.factories"]
    assert "servonet.hardware.meca500" in graph["servonet.hardware.factories"]  # imported inside a function


def test_no_import_cycle():
    found = cycles(import_graph())
    assert not found, "import cycles (each list imports itself round): " + "; ".join(" <-> ".join(c) for c in found)


def test_no_module_over_300_lines_without_a_reason_at_its_top():
    too_long = []
    for name, path in _modules().items():
        text = path.read_text()
        lines = text.count("\n")
        if lines > MAX_LINES and not REASON.search(ast.get_docstring(ast.parse(text)) or ""):
            too_long.append(f"{name} ({lines} lines)")
    assert not too_long, (
        f"modules over {MAX_LINES} lines; split them by concept, or state why in the module docstring "
        f"('Longer than 300 lines because ...'): {', '.join(too_long)}"
    )
