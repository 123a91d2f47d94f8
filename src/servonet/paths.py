"""Where servonet writes: the ``paths`` config group (``conf/paths/default.yaml``) and its schema.

Every root config takes ``- paths: default``; run folders, dataset and cache
folders and the MLflow tracking URI are interpolated from it (``${paths.mlflow_uri}``),
so each is written once. Code that runs outside a Hydra app (the policy
registry's fallback, notebooks, shell scripts) reads the same file through
:func:`default_paths`.

The root is resolved once, by :func:`runs_root` (the ``${servonet.root:}`` resolver),
to an absolute folder that does not depend on where a command starts:
``$SERVONET_ROOT``, else ``<checkout>/runs`` when the configs are a source checkout's
``conf/`` (editable install), else ``$XDG_DATA_HOME/servonet`` (``~/.local/share/servonet``)
for an installed wheel. So every CLI, ``scripts/mlflow_ui.sh`` and the notebooks see
one store from any working directory.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from servonet.conf import CONF_DIR
from servonet.config_utils import as_schema

__all__ = ["ROOT_ENV", "PathsConfig", "runs_root", "default_paths", "claim_out_folder", "register"]

ROOT_ENV = "SERVONET_ROOT"
ROOT_RESOLVER = "servonet.root"


def runs_root() -> str:
    """The absolute default ``paths.root_dir`` (see the module docstring for the order)."""
    if os.environ.get(ROOT_ENV):
        return str(Path(os.environ[ROOT_ENV]).expanduser().resolve())
    checkout = CONF_DIR.parent
    if CONF_DIR.name == "conf" and (checkout / "pyproject.toml").is_file():
        return str(checkout / "runs")
    data_home = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    return str(data_home.expanduser().resolve() / "servonet")


if not OmegaConf.has_resolver(ROOT_RESOLVER):
    OmegaConf.register_new_resolver(ROOT_RESOLVER, runs_root)


@dataclass
class PathsConfig:
    """Folders and stores (a relative path given on the command line is relative to the working directory).

    Attributes:
        root_dir: everything below is under it by default (default: :func:`runs_root`).
        data_dir: datasets.
        cache_dir: decoded image caches.
        hydra_dir: Hydra's run and sweep folders.
        mlflow_uri: MLflow tracking URI (a ``sqlite:///`` file keeps artifacts next to it).
    """

    root_dir: str = MISSING
    data_dir: str = MISSING
    cache_dir: str = MISSING
    hydra_dir: str = MISSING
    mlflow_uri: str = MISSING


def default_paths() -> PathsConfig:
    """``conf/paths/default.yaml`` resolved, for code outside a composed config."""
    node = OmegaConf.load(CONF_DIR / "paths" / "default.yaml")
    return as_schema({k: v for k, v in node.items() if k != "defaults"}, PathsConfig)


def claim_out_folder(out: str | Path, record: str) -> Path:
    """Refuses an ``out`` that already holds anything: a record is never overwritten.

    Args:
        out: the folder a command is about to write its record into.
        record: what it writes, for the message (``"a servo record"``, ``"an evaluation report"``).

    Returns:
        ``out`` as a Path (it may not exist yet: nothing is created here).

    Raises:
        ConfigError: ``out`` exists and is not an empty folder (nothing was written).
    """
    from servonet.errors import ConfigError

    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        held = sorted(p.name for p in out.iterdir())[:4] if out.is_dir() else ["a file"]
        raise ConfigError(
            f"out={out} already holds {', '.join(held)}: {record} is never overwritten and nothing was "
            "written. Give a new out= (the default is a fresh timestamped folder) or remove that one"
        )
    return out


def register(cs: ConfigStore) -> None:
    """Stores ``paths/schema``."""
    cs.store(group="paths", name="schema", node=PathsConfig)
