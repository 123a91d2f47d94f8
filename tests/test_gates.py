"""The lint and type gates: one version of each tool, hooks that match it, the PEP 561 marker."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def _dev_pins() -> dict[str, str]:
    dev = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]["dev"]
    pins = {}
    for spec in dev:
        pinned = re.fullmatch(r"([A-Za-z0-9_.-]+)==(\S+)", spec)
        assert pinned, f"pyproject.toml dev extra {spec!r} is not pinned as NAME==VERSION"
        pins[pinned[1]] = pinned[2]
    return pins


def test_the_gate_tools_are_pinned_in_the_dev_extras():
    pins = _dev_pins()  # every dev requirement is NAME==VERSION (fullmatch fails otherwise)
    assert {"ruff", "mypy"} <= set(pins)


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
