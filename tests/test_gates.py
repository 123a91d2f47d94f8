"""The lint and type gates: one version of each tool, hooks that match it, the PEP 561 marker."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def _dev_pins() -> dict[str, str]:
    """``{name: version}`` of the dev extras pinned exactly (``NAME==VERSION``)."""
    dev = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]["dev"]
    return {m[1]: m[2] for spec in dev if (m := re.fullmatch(r"([A-Za-z0-9_.-]+)==(\S+)", spec))}


def test_the_gate_tools_are_pinned_exactly_and_constrained_alike():
    pins = _dev_pins()  # a gate that moves with a new release would fail code that did not change
    constraints = dict(
        line.split("==", 1) for line in (REPO / "constraints.txt").read_text().splitlines() if "==" in line
    )
    for tool in ("ruff", "mypy"):
        assert tool in pins, f"pyproject.toml dev extra {tool} is not pinned as {tool}==VERSION"
        assert constraints[tool].strip() == pins[tool]


def test_pre_commit_runs_ruff_format_nbstripout_and_mypy_at_the_pinned_versions():
    config = yaml.safe_load((REPO / ".pre-commit-config.yaml").read_text())
    hooks = {hook["id"]: repo for repo in config["repos"] for hook in repo["hooks"]}
    assert set(hooks) == {"ruff", "ruff-format", "nbstripout", "mypy"}
    assert hooks["ruff"]["rev"] == hooks["ruff-format"]["rev"] == f"v{_dev_pins()['ruff']}"
    (mypy,) = hooks["mypy"]["hooks"]
    assert hooks["mypy"]["repo"] == "local" and mypy["entry"] == "scripts/typecheck.sh"  # the venv's pinned mypy


def test_the_package_ships_its_pep_561_marker():
    package_data = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "py.typed" in package_data["servonet"]
    assert (REPO / "src" / "servonet" / "py.typed").is_file()


def test_no_test_expects_a_bare_exception():
    """``pytest.raises(Exception, ...)`` passes on any bug that raises: each test names the error type."""
    blind = re.compile(r"pytest\.raises\(\s*(?:Base)?Exception\b")
    found = [
        f"{path.relative_to(REPO)}:{n}"
        for path in sorted((REPO / "tests").rglob("*.py"))
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if blind.search(line) and path.name != "test_gates.py"
    ]
    assert not found, "name the error type (ConfigError, HardwareError, ...): " + ", ".join(found)
