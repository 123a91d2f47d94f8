"""The configs ship with the package: pyproject lists every package, and a wheel composes from its own copy."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import servonet
from servonet.conf import CONF_DIR, CONFIG_PATH

REPO = Path(__file__).resolve().parents[1]
SRC = Path(servonet.__file__).resolve().parent


def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text())


def test_pyproject_lists_every_package_and_maps_conf():
    setuptools = _pyproject()["tool"]["setuptools"]
    on_disk = {".".join(("servonet", *p.parent.relative_to(SRC).parts)).rstrip(".") for p in SRC.rglob("__init__.py")}
    assert set(setuptools["packages"]) == on_disk | {"servonet.conf"}
    assert setuptools["package-dir"]["servonet.conf"] == "conf"
    assert CONFIG_PATH == "pkg://servonet.conf"
    assert CONF_DIR == REPO / "conf"  # the editable install reads the repository's folder


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_wheel_composes_from_its_own_conf(tmp_path):
    tree, wheels, site, cwd = tmp_path / "tree", tmp_path / "wheels", tmp_path / "site", tmp_path / "cwd"
    cwd.mkdir()
    # pip builds in the source folder (setuptools' build/): a copy keeps the checkout clean and the
    # wheel free of files an earlier build left there.
    tree.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, tree / name)
    for name in ("src", "conf"):
        shutil.copytree(REPO / name, tree / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", str(tree), "--no-deps", "-w", str(wheels)], check=True, timeout=240)
    (wheel,) = wheels.glob("servonet-*.whl")
    subprocess.run([*pip, "install", "--no-deps", "--target", str(site), str(wheel)], check=True, timeout=120)
    shipped = site / "servonet" / "conf"
    assert sorted(p.relative_to(shipped) for p in shipped.rglob("*.yaml")) == sorted(
        p.relative_to(CONF_DIR) for p in CONF_DIR.rglob("*.yaml")
    )
    assert (shipped / "force_sensor" / "bota_dummy.json").is_file()
    assert (site / "servonet" / "py.typed").is_file()  # PEP 561 marker
    # A value only the wheel's copy has proves where the app composed from.
    train_yaml = shipped / "train.yaml"
    train_yaml.write_text(train_yaml.read_text().replace("seed: 0\n", "seed: 4242\n"))
    env = {**os.environ, "PYTHONPATH": str(site)}
    run = subprocess.run(
        [sys.executable, "-m", "servonet.cli.train", "--cfg", "job"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert "seed: 4242\n" in run.stdout and "model:\n" in run.stdout
    where = subprocess.run(
        [sys.executable, "-c", "import servonet.conf as c; print(c.CONF_DIR)"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert Path(where.stdout.strip()) == shipped.resolve()
