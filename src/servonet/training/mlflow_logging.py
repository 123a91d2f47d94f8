"""MLflow run set-up and bookkeeping through Lightning's ``MLFlowLogger``."""

from __future__ import annotations

import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import instantiate
from lightning.pytorch.loggers import MLFlowLogger
from omegaconf import DictConfig

from servonet.config_utils import flatten_config
from servonet.tracking import default_artifact_location

__all__ = ["build_logger", "git_commit", "log_artifacts"]

_CODE_DIR = Path(__file__).resolve().parent


def git_commit(repo: Path = _CODE_DIR) -> str:
    """HEAD commit of the checkout holding ``repo`` (default: this code).

    With ``-dirty`` when the tree has changes, or ``"unknown"`` outside git (e.g. installed
    from a wheel).
    """
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            timeout=10,
        )
        return head.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _hydra_tags() -> tuple[str | None, dict[str, str]]:
    """(model option name, sweep tags) from the running Hydra job, if any."""
    if not HydraConfig.initialized():
        return None, {}
    hc = HydraConfig.get()
    tags = {}
    if hc.mode == RunMode.MULTIRUN:
        tags = {"hydra_sweep_dir": str(hc.sweep.dir), "hydra_job_num": str(hc.job.num)}
    return hc.runtime.choices.get("model"), tags


def build_logger(cfg: DictConfig, kind: str, dataset_hash: str) -> MLFlowLogger:
    """Instantiates ``cfg.logger`` and logs the flattened config, dataset hash and git commit as params.

    Args:
        cfg: the resolved ``servonet-train`` config (``logger`` not null).
        kind: dataset kind (``coarse`` | ``refine``; meta.json ``kind``): the experiment name.
        dataset_hash: the DataModule's content hash.

    Returns:
        The logger, its run created.
    """
    node = cfg.logger
    model_choice, tags = _hydra_tags()
    commit = git_commit()
    tags |= {str(k): str(v) for k, v in cfg.tags.items()}
    tags |= {"dataset_kind": kind, "dataset_hash": dataset_hash, "mlflow.source.git.commit": commit}
    if model_choice:
        tags["model"] = model_choice
    overrides: dict[str, Any] = {"tags": tags}
    if node.get("experiment_name") is None:
        overrides["experiment_name"] = f"servonet-{kind}"
    if node.get("run_name") is None:
        filters = ".".join(str(f) for f in cfg.model.conv_filters)
        overrides["run_name"] = f"{model_choice or 'model'}-c{filters}-d{cfg.model.dense_units}"
    if node.get("artifact_location") is None:
        overrides["artifact_location"] = default_artifact_location(str(node.tracking_uri))
    logger: MLFlowLogger = instantiate(node, **overrides)
    logger.log_hyperparams(flatten_config(cfg) | {"dataset_hash": dataset_hash, "git_commit": commit})
    return logger


def log_artifacts(logger: MLFlowLogger, files: Mapping[str, list[Path]]) -> None:
    """Uploads ``{artifact folder ("" = root): [local files]}`` to the logger's run."""
    for folder, paths in files.items():
        for path in paths:
            logger.experiment.log_artifact(logger.run_id, str(path), folder or None)
