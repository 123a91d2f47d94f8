"""The test lanes: the fast lane's rule for skipping whole modules agrees with what each module declares."""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import _WHOLLY_SLOW

TESTS = Path(__file__).resolve().parent


def _marks_itself_slow(tree: ast.Module) -> bool:
    """Whether the module-level ``pytestmark`` is ``pytest.mark.slow`` or a list holding it (read by the AST)."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets):
            marks = node.value.elts if isinstance(node.value, ast.List) else [node.value]
            return any(ast.unparse(m) == "pytest.mark.slow" for m in marks)
    return False


def test_the_fast_lane_skips_exactly_the_modules_marked_slow_as_a_whole():
    modules = sorted(TESTS.rglob("test_*.py"))
    assert len(modules) > 50
    wrong = [
        p.relative_to(TESTS)
        for p in modules
        if bool(_WHOLLY_SLOW.search(text := p.read_text())) != _marks_itself_slow(ast.parse(text))
    ]
    assert wrong == []  # a module the text rule skips but that holds fast tests (or the converse)
    skipped = {p.name for p in modules if _WHOLLY_SLOW.search(p.read_text())}
    assert {"test_mlflow_ui.py", "test_twin_servo.py", "test_deploy_policy.py"} <= skipped
    assert "test_configs.py" not in skipped


def test_the_hook_skips_a_wholly_slow_module_only_in_the_fast_lane():
    from types import SimpleNamespace

    from conftest import pytest_ignore_collect

    def lane(markexpr: str):
        return SimpleNamespace(getoption=lambda name: markexpr if name == "markexpr" else None)

    slow, fast = TESTS / "test_mlflow_ui.py", TESTS / "test_configs.py"
    assert pytest_ignore_collect(slow, lane("not slow")) is True
    assert pytest_ignore_collect(fast, lane("not slow")) is None  # collected, its slow tests deselected by mark
    assert pytest_ignore_collect(slow, lane("")) is None  # the full lane imports everything
    assert pytest_ignore_collect(TESTS / "conftest.py", lane("not slow")) is None
