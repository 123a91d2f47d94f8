"""Where servonet writes: the ``paths`` config group (``conf/paths/default.yaml``) and its schema.

Every root config takes ``- paths: default``; run folders, dataset and cache
folders and the MLflow tracking URI are interpolated from it (``${paths.mlflow_uri}``),
so each is written once. Code that runs outside a Hydra app (the policy
registry's fallback, notebooks, shell scripts) reads the same file through
:func:`default_paths`.
"""

from __future__ import annotations

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from servonet.conf import CONF_DIR
from servonet.config_utils import as_schema

__all__ = ["PathsConfig", "default_paths", "register"]


@dataclass
class PathsConfig:
    """Folders and stores (relative paths: to the working directory).

    Attributes:
        root_dir: everything below is under it by default.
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


def register(cs: ConfigStore) -> None:
    """Stores ``paths/schema``."""
    cs.store(group="paths", name="schema", node=PathsConfig)
