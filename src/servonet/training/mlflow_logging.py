"""MLflow run set-up and bookkeeping through Lightning's ``MLFlowLogger``."""

from __future__ import annotations

import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from lightning.pytorch.loggers import MLFlowLogger
from omegaconf import DictConfig

from servonet.config_utils import flatten_config
from servonet.tracking import (
    TAG_PREFIX,
    dataset_input,
    default_artifact_location,
    mark_experiment,
    run_tags,
    store_lock,
)

__all__ = ["build_logger", "start_system_metrics", "finish", "git_commit", "log_artifacts"]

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


def _model_choice() -> str | None:
    """The ``model=`` option of the running Hydra job, if any."""
    return HydraConfig.get().runtime.choices.get("model") if HydraConfig.initialized() else None


def build_logger(cfg: DictConfig, kind: str, dataset_hash: str, dataset_paths: Sequence[str] = ()) -> MLFlowLogger:
    """Instantiates ``cfg.logger``; logs the flattened config, the datasets, the tags; starts system metrics.

    Args:
        cfg: the resolved ``servonet-train`` config (``logger`` not null).
        kind: dataset kind (``coarse`` | ``refine``; meta.json ``kind``): the experiment name.
        dataset_hash: the DataModule's content hash.
        dataset_paths: the dataset folders, logged as the run's ``training`` inputs (``mlflow.data``).

    Returns:
        The logger, its run created.
    """
    node = cfg.logger
    model_choice = _model_choice()
    commit = git_commit()
    tags = {str(k): str(v) for k, v in cfg.tags.items()}
    tags |= run_tags("train", dataset_kind=kind, dataset_hash=dataset_hash, model=model_choice)
    tags["mlflow.source.git.commit"] = commit
    overrides: dict[str, Any] = {"tags": tags}
    if node.get("experiment_name") is None:
        overrides["experiment_name"] = f"servonet-{kind}"
    if node.get("run_name") is None:
        filters = ".".join(str(f) for f in cfg.model.conv_filters)
        name = f"{model_choice or 'model'}-c{filters}-d{cfg.model.dense_units}"
        job = tags.get(TAG_PREFIX + "sweep_job")
        overrides["run_name"] = name if job is None else f"{tags[TAG_PREFIX + 'sweep']}-{job}-{name}"
    if node.get("artifact_location") is None:
        overrides["artifact_location"] = default_artifact_location(str(node.tracking_uri))
    with store_lock(str(node.tracking_uri)):  # parallel sweep jobs: one creates the store and experiment
        logger: MLFlowLogger = instantiate(node, **overrides)
        client = logger.experiment  # creates the experiment and the run
    logger.log_hyperparams(flatten_config(cfg) | {"dataset_hash": dataset_hash, "git_commit": commit})
    mark_experiment(client, str(logger.experiment_id))  # set once the run exists
    if dataset_paths:
        client.log_inputs(logger.run_id, datasets=[dataset_input(p, "training") for p in dataset_paths])
    return logger


def start_system_metrics(logger: MLFlowLogger, tracking_uri: str, period_s: float | None) -> Any:
    """MLflow's ``SystemMetricsMonitor`` (CPU, memory, disk, network as ``system/*``) on the logger's run.

    Kept apart from the logger, which Lightning pickles into ``ddp_spawn`` workers (a thread does not pickle).

    Returns:
        The started monitor, or None when ``period_s`` is None.
    """
    if period_s is None:
        return None
    from mlflow.system_metrics.system_metrics_monitor import SystemMetricsMonitor

    monitor = SystemMetricsMonitor(logger.run_id, sampling_interval=float(period_s), tracking_uri=tracking_uri)
    monitor.start()
    return monitor


def finish(logger: MLFlowLogger, monitor: Any, status: str) -> None:
    """Stops ``monitor`` (if any) and ends the logger's run with ``status`` (``FINISHED`` | ``FAILED``)."""
    if monitor is not None:
        monitor.finish()
    if status == "FINISHED":
        logger.experiment.set_terminated(logger.run_id, "FINISHED")
    else:
        logger.finalize("failed")


def log_artifacts(logger: MLFlowLogger, files: Mapping[str, list[Path]]) -> None:
    """Uploads ``{artifact folder ("" = root): [local files]}`` to the logger's run."""
    for folder, paths in files.items():
        for path in paths:
            logger.experiment.log_artifact(logger.run_id, str(path), folder or None)
