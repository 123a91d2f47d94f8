"""The ``paths`` group is the one source of where servonet writes: one override moves every app."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from conftest import compose_app
from servonet.conf import CONF_DIR
from servonet.paths import default_paths
from servonet.schemas import register_all

ROOTS = sorted(p.stem for p in CONF_DIR.glob("*.yaml"))
URI_KEYS = {"train": "logger.tracking_uri", "servo": "record.tracking_uri", "evaluate": "mlflow.tracking_uri"}
URI_KEYS["export"] = "registry.tracking_uri"


def _overrides(root: str) -> list[str]:
    return {
        "servo": ["policy.coarse=x"],
        "export": ["checkpoint=a", "out=b"],
        "calibrate": ["policy=p"],
        "data_tools": ["cmd=check", "dir=d"],
    }.get(root, [])


REPO_RUNS = str(CONF_DIR.parent / "runs")


@pytest.mark.slow  # composes every root config
def test_every_root_takes_the_paths_group():
    assert ROOTS == [
        "calibrate",
        "collect",
        "data_tools",
        "evaluate",
        "export",
        "render",
        "servo",
        "train",
        "twin",
        "workspace",
    ]
    for root in ROOTS:
        assert compose_app(root, _overrides(root)).paths.root_dir == REPO_RUNS  # absolute: the checkout's runs/


@pytest.mark.slow  # composes every root twice
@pytest.mark.parametrize("root", sorted(URI_KEYS))
def test_one_root_dir_override_moves_the_mlflow_store(root, tmp_path):
    cfg = compose_app(root, [*_overrides(root), f"paths.root_dir={tmp_path}"])
    assert OmegaConf.select(cfg, URI_KEYS[root]) == f"sqlite:///{tmp_path}/mlflow.db"
    default = compose_app(root, _overrides(root))
    assert OmegaConf.select(default, URI_KEYS[root]) == f"sqlite:///{REPO_RUNS}/mlflow.db" == default_paths().mlflow_uri


def test_run_data_and_cache_folders_follow_the_root(tmp_path):
    collect = compose_app("collect", [f"paths.root_dir={tmp_path}"])
    assert collect.out == f"{tmp_path}/data/coarse"
    train = compose_app("train", [f"paths.root_dir={tmp_path}"])
    assert list(train.data.paths) == [f"{tmp_path}/data/coarse"] and train.data.cache_dir == f"{tmp_path}/cache"
    assert compose_app("servo", ["policy.coarse=x", f"paths.root_dir={tmp_path}"]).out.startswith(f"{tmp_path}/servo/")
    register_all()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        hydra_node = compose("render", [f"paths.root_dir={tmp_path}"], return_hydra_config=True).hydra
    assert hydra_node.run.dir.startswith(f"{tmp_path}/hydra/")


def test_the_mlflow_uri_is_written_once():
    in_conf = [p.relative_to(CONF_DIR) for p in CONF_DIR.rglob("*.yaml") if "mlflow.db" in p.read_text()]
    assert in_conf == [Path("paths/default.yaml")]
    src = Path(default_paths.__code__.co_filename).parent
    assert [p for p in src.rglob("*.py") if "sqlite:///runs" in p.read_text()] == []


def test_a_mistyped_paths_key_fails_at_composition():
    with pytest.raises(ConfigCompositionException, match="root_dirr"):
        compose_app("train", ["paths.root_dirr=/x"])


@pytest.mark.slow  # imports torch and Lightning (the DataModule)
def test_group_nodes_that_interpolate_the_root_keep_their_values_when_typed(tmp_path):
    """A group node merged onto its schema loses the root: ``${paths.*}`` must resolve before (demo defaults)."""
    from servonet.config_utils import as_schema
    from servonet.data import VelocityDataModule
    from servonet.hardware.config import Meca500Config

    robot = compose_app("servo", ["policy.coarse=x", "robot=meca500", f"paths.root_dir={tmp_path}"]).robot
    assert as_schema(robot, Meca500Config).target_snapshot_dir == f"{tmp_path}/operator"
    data = VelocityDataModule(compose_app("train", [f"paths.root_dir={tmp_path}"]).data).cfg
    assert data.cache_dir == f"{tmp_path}/cache" and data.paths == [f"{tmp_path}/data/coarse"]


def test_the_root_does_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    """Resolved once, absolute: <checkout>/runs from anywhere; $SERVONET_ROOT moves it; a wheel uses XDG_DATA_HOME."""
    import subprocess
    import sys

    from servonet import paths

    run = subprocess.run(
        [sys.executable, "-c", "from servonet.paths import default_paths as d; print(d().mlflow_uri)"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    assert run.stdout.strip() == f"sqlite:///{REPO_RUNS}/mlflow.db"
    monkeypatch.setenv("SERVONET_ROOT", str(tmp_path / "store"))
    assert default_paths().root_dir == str(tmp_path / "store")
    monkeypatch.delenv("SERVONET_ROOT")
    monkeypatch.setattr(paths, "CONF_DIR", tmp_path / "site" / "servonet" / "conf")  # an installed wheel's
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert paths.runs_root() == str(tmp_path / "xdg" / "servonet")
