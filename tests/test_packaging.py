"""The configs ship with the package: pyproject lists every package, and a wheel composes from its own copy."""

from __future__ import annotations

import os
import shutil
import subprocess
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


def _requirements() -> list[str]:
    project = _pyproject()["project"]
    return [*project["dependencies"], *(r for extra in project["optional-dependencies"].values() for r in extra)]


def test_constraints_pin_every_dependency_inside_its_range():
    """constraints.txt is the exact set of the scripts; each pin satisfies pyproject's compatible range."""
    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    pins = {}
    for line in (REPO / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            pins[canonicalize_name(name)] = version.strip()
    for text in _requirements():
        req = Requirement(text)
        assert req.specifier, f"{text}: give a compatible range, not a bare name"
        pinned = pins.get(canonicalize_name(req.name))
        assert pinned is not None, f"{req.name} is not pinned in constraints.txt"
        assert req.specifier.contains(pinned, prereleases=True), f"{req.name}=={pinned} outside {req.specifier}"
    torch = next(Requirement(t) for t in _requirements() if t.startswith("torch>"))
    assert not torch.specifier.contains("2.15.0")  # capped: pip never reaches for a newer CUDA build
    requires = _pyproject()["project"]["requires-python"]
    assert requires == ">=3.11,<3.14"
    assert "3.11" in (REPO / "README.md").read_text() and "3.13" in (REPO / "README.md").read_text()


@pytest.mark.slow
@pytest.mark.timeout(420)
def test_pip_install_dot_then_the_console_script_composes_from_the_installed_conf(tmp_path):
    """``pip install .`` (not editable) into a fresh venv, then ``servonet-train --cfg job`` from elsewhere.

    The venv sees this venv's site-packages for the dependencies (a .pth line: torch is not copied
    again), and its own non-editable servonet first.
    """
    import site
    import venv

    tree, env_dir, cwd = tmp_path / "tree", tmp_path / "venv", tmp_path / "cwd"
    cwd.mkdir()
    # pip builds in the source folder (setuptools' build/): a copy keeps the checkout clean and the
    # package free of files an earlier build left there.
    tree.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, tree / name)
    for name in ("src", "conf"):
        shutil.copytree(REPO / name, tree / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    (site_dir,) = Path(env_dir, "lib").glob("python3*/site-packages")
    (site_dir / "servonet_deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    pip = [str(py), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "install", "--no-deps", str(tree)], check=True, timeout=300)
    shipped = site_dir / "servonet" / "conf"
    assert sorted(p.relative_to(shipped) for p in shipped.rglob("*.yaml")) == sorted(
        p.relative_to(CONF_DIR) for p in CONF_DIR.rglob("*.yaml")
    )
    assert (shipped / "force_sensor" / "bota_dummy.json").is_file()
    assert (site_dir / "servonet" / "py.typed").is_file()  # PEP 561 marker
    # A value only the installed copy has proves where the app composed from.
    train_yaml = shipped / "train.yaml"
    train_yaml.write_text(train_yaml.read_text().replace("seed: 0\n", "seed: 4242\n"))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SERVONET_ROOT")}
    env["XDG_DATA_HOME"] = str(tmp_path / "xdg")
    run = subprocess.run(
        [str(env_dir / "bin" / "servonet-train"), "--cfg", "job", "--resolve"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert "seed: 4242\n" in run.stdout and "model:\n" in run.stdout
    # an installed package keeps its outputs in one place, not in the working directory
    assert f"root_dir: {tmp_path / 'xdg' / 'servonet'}\n" in run.stdout
    where = subprocess.run(
        [str(py), "-c", "import servonet.conf as c; print(c.CONF_DIR)"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert Path(where.stdout.strip()) == shipped.resolve()
