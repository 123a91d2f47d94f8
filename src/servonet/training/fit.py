"""``train(cfg) -> best val_loss``: one training run of the velocity CNN, tracked in MLflow."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from lightning.pytorch.callbacks import EarlyStopping, LearningRateMonitor, ModelCheckpoint
from omegaconf import DictConfig, OmegaConf

from servonet.config_utils import validate_config
from servonet.errors import ConfigError, TrainingError
from servonet.heads import OFFSET, HeadSpec, split_model
from servonet.models import OUTPUT_DIM, VelocityRegressor, linear_direction_angle_deg, load_checkpoint, offset_error_mm
from servonet.training.history import EpochHistory
from servonet.training.mlflow_logging import build_logger, finish, log_artifacts, start_system_metrics
from servonet.training.plots import plot_learning_curves, plot_predictions

log = logging.getLogger(__name__)

__all__ = ["train", "resolve_out_dir", "load_best_weights", "predict_dataloader", "summary_metrics"]


def resolve_out_dir(cfg: DictConfig) -> Path:
    """``cfg.out_dir``, else the running Hydra job's output folder (created)."""
    if cfg.out_dir is not None:
        out = Path(cfg.out_dir)
    elif HydraConfig.initialized():
        out = Path(HydraConfig.get().runtime.output_dir)
    else:
        raise ConfigError("out_dir is null and no Hydra job is running: set out_dir=DIR")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _build_callbacks(nodes: DictConfig, out_dir: Path, has_logger: bool) -> list[L.Callback]:
    callbacks = []
    for name, node in nodes.items():
        key = str(name)  # DictConfig keys are typed str | bytes | int | ...; these are YAML strings
        if node is None:
            continue
        extra = {"dirpath": str(out_dir / "checkpoints")} if "dirpath" in node and node.dirpath is None else {}
        callback = instantiate(node, **extra)
        if not isinstance(callback, L.Callback):
            raise ConfigError(f"callbacks.{key}: {node._target_} is not a lightning Callback")
        if isinstance(callback, LearningRateMonitor) and not has_logger:
            log.info("callbacks.%s (LearningRateMonitor) left out: logger is null", key)
            continue
        callbacks.append(callback)
    return callbacks


def load_best_weights(model: L.LightningModule, ckpt_path: str | Path) -> dict[str, Any]:
    """Loads a checkpoint's ``state_dict`` into ``model`` (``weights_only=True``); returns the checkpoint.

    Raises:
        TrainingError: the checkpoint holds objects other than tensors and plain containers.
    """
    ckpt = load_checkpoint(ckpt_path, TrainingError)
    model.load_state_dict(ckpt["state_dict"])
    return ckpt


@torch.no_grad()
def predict_dataloader(model: torch.nn.Module, loader: Any) -> tuple[np.ndarray, np.ndarray]:
    """(predictions, labels), each (N, 6) float32, of ``model`` in eval mode over ``loader``."""
    was_training = model.training
    model.eval()
    device = next(model.parameters()).device
    preds, labels = [], []
    for images, y in loader:
        preds.append(model(images.to(device)).cpu())
        labels.append(y)
    model.train(was_training)
    if not preds:
        return np.zeros((0, OUTPUT_DIM), np.float32), np.zeros((0, OUTPUT_DIM), np.float32)
    return torch.cat(preds).numpy(), torch.cat(labels).numpy()


def summary_metrics(pred: np.ndarray, label: np.ndarray, head: HeadSpec | None = None) -> dict[str, float]:
    """``val_loss`` (MSE), ``val_mae``, ``val_mae_v1…v6`` and ``val_lin_angle_deg`` over whole arrays.

    The offset head adds ``val_offset_error_mm`` (mean Euclidean error of the linear offset, mm).
    """
    err = pred - label
    out = {"val_loss": float(np.mean(err**2)), "val_mae": float(np.mean(np.abs(err)))}
    out |= {f"val_mae_v{k + 1}": float(np.mean(np.abs(err[:, k]))) for k in range(OUTPUT_DIM)}
    angles = linear_direction_angle_deg(torch.from_numpy(pred), torch.from_numpy(label))
    if angles.numel():
        out["val_lin_angle_deg"] = float(angles.mean())
    if head is not None and head.kind == OFFSET:
        errors = offset_error_mm(torch.from_numpy(pred), torch.from_numpy(label), head.offset_scale_mm)
        out["val_offset_error_mm"] = float(errors.mean())
    return out


def train(cfg: DictConfig, datamodule: L.LightningDataModule | None = None) -> float:
    """Fits :class:`VelocityRegressor` on ``cfg.data``, restores the best weights, records the run.

    Writes under ``out_dir``: ``checkpoints/best-*.ckpt``, ``config.yaml`` (resolved),
    ``plots/learning_curves.png``, ``plots/val_predictions.png`` and ``metrics.json``
    (metrics of the restored best model on the validation split), and uploads them
    to the MLflow run with ``best_val_*`` metrics.

    Args:
        cfg: composed ``servonet-train`` config (``conf/train.yaml``).
        datamodule: a ready DataModule with the batch contract of
            :class:`servonet.data.VelocityDataModule` (``meta["kind"]`` and
            ``dataset_hash`` attributes); default: built from ``cfg.data``.

    Returns:
        The best monitored value (``val_loss`` by default), for Hydra sweepers: the restored
        best model's value over the whole validation split, the ``best_<monitor>`` metric
        of the MLflow run (the checkpoint's score when that metric is not computed there).

    Raises:
        ConfigError: bad ``ckpt_path``, ``out_dir`` or callback node.
        TrainingError: no monitored metric was produced, or a checkpoint is not weights-only.
    """
    threads = torch.get_num_threads()
    if cfg.torch_threads is not None:
        torch.set_num_threads(int(cfg.torch_threads))
    try:
        return _train(cfg, datamodule)
    finally:
        torch.set_num_threads(threads)


def _train(cfg: DictConfig, datamodule: Any) -> float:  # a VelocityDataModule (meta, dataset_hash) or None
    L.seed_everything(int(cfg.seed), workers=True)
    out_dir = resolve_out_dir(cfg)
    if cfg.ckpt_path is not None:
        if not Path(cfg.ckpt_path).is_file():
            raise ConfigError(f"ckpt_path={cfg.ckpt_path}: no such checkpoint file")
        load_checkpoint(cfg.ckpt_path, TrainingError, "ckpt_path")  # refused here, not inside Lightning
    validate_config(cfg, ("model",))  # the head and its scales, also when train() is called without the CLI
    head = split_model(cfg.model)[1]
    if datamodule is None:
        from servonet.data import VelocityDataModule

        datamodule = VelocityDataModule(cfg.data, head=head)
    data_head = getattr(datamodule, "head", HeadSpec())  # a DataModule without one serves direction labels
    if data_head != head:
        raise ConfigError(f"model.head={head} but the DataModule serves the labels of {data_head}")
    kind, dataset_hash = str(datamodule.meta.get("kind", "unknown")), str(datamodule.dataset_hash)

    model = VelocityRegressor(model=cfg.model, input_hw=cfg.data.image_hw, optim=cfg.optim)
    callbacks = _build_callbacks(cfg.callbacks, out_dir, has_logger=cfg.logger is not None)
    history = EpochHistory()
    paths = [str(p) for p in cfg.data.paths]
    logger = build_logger(cfg, kind, dataset_hash, paths) if cfg.logger is not None else None
    system = None
    if logger is not None:
        system = start_system_metrics(logger, str(cfg.logger.tracking_uri), cfg.system_metrics_s)
    trainer: L.Trainer = instantiate(
        cfg.trainer, callbacks=[*callbacks, history], logger=logger or False, default_root_dir=str(out_dir)
    )
    # Trainer.callbacks is set by its callback connector, not declared in the class
    callbacks_in_use: list[L.Callback] = trainer.callbacks  # type: ignore[attr-defined]
    ckpt_cb = next((c for c in callbacks_in_use if isinstance(c, ModelCheckpoint)), None)
    early = next((c for c in callbacks_in_use if isinstance(c, EarlyStopping)), None)
    monitor = ckpt_cb.monitor if ckpt_cb is not None and ckpt_cb.monitor else "val_loss"
    try:
        trainer.fit(model, datamodule=datamodule, ckpt_path=cfg.ckpt_path)
        best_score = ckpt_cb.best_model_score if ckpt_cb is not None else None
        best_path = ckpt_cb.best_model_path if ckpt_cb is not None else ""
        if best_path and best_score is not None:
            load_best_weights(model, best_path)
            best = float(best_score)
        elif monitor in trainer.callback_metrics:
            best = float(trainer.callback_metrics[monitor])
        else:
            raise TrainingError(f"no '{monitor}' was logged: does the validation split hold samples?")
        if trainer.is_global_zero:
            summary = _record(cfg, trainer, model, datamodule, history, (logger, system), out_dir, best_path, early)
            # what sweepers optimise is what MLflow shows as best_<monitor> (the restored model, whole split)
            best = summary.get(monitor, best)
    except BaseException:
        if logger is not None:
            finish(logger, system, "FAILED")
        raise
    return best


def _record(
    cfg: DictConfig,
    trainer: L.Trainer,
    model: VelocityRegressor,
    datamodule: Any,  # a VelocityDataModule: val_dataloader() and meta
    history: EpochHistory,
    tracking: tuple[Any, Any],  # (MLFlowLogger or None, its system-metrics monitor or None)
    out_dir: Path,
    best_path: str,
    early: EarlyStopping | None,
) -> dict[str, float]:
    """Writes and uploads the run's artefacts (rank 0 only); returns the restored model's ``val_*`` metrics."""
    logger, system = tracking
    plots = out_dir / "plots"
    plots.mkdir(exist_ok=True)
    config_yaml = out_dir / "config.yaml"
    OmegaConf.save(cfg, config_yaml, resolve=True)
    files: dict[str, list[Path]] = {"": [config_yaml], "plots": []}
    if history.rows and cfg.plots.enabled:
        files["plots"].append(plot_learning_curves(history.rows, plots / "learning_curves.png", cfg.plots.dpi))
    pred, label = predict_dataloader(model, datamodule.val_dataloader())
    summary: dict[str, float] = {}
    if len(pred):
        summary = summary_metrics(pred, label, model.head)
        if cfg.plots.enabled:
            files["plots"].append(
                plot_predictions(
                    pred, label, plots / "val_predictions.png", cfg.plots.dpi, cfg.plots.scatter_max_points
                )
            )
    stopped = int(early.stopped_epoch) if early is not None and early.stopped_epoch else None
    record = {
        "mlflow_run_id": logger.run_id if logger is not None else None,
        "mlflow_experiment_id": logger.experiment_id if logger is not None else None,
        "best_checkpoint": best_path or None,
        "epochs_run": trainer.current_epoch,
        "global_step": trainer.global_step,
        "world_size": trainer.world_size,
        "early_stopped_epoch": stopped,
        "val": summary,
        "meta": {k: v for k, v in datamodule.meta.items() if k != "datasets"},
    }
    metrics_json = out_dir / "metrics.json"
    metrics_json.write_text(json.dumps(record, indent=2, default=str))
    files[""].append(metrics_json)
    if best_path:
        files["checkpoints"] = [Path(best_path)]
    if logger is not None:
        logger.log_metrics({f"best_{k}": v for k, v in summary.items()}, step=trainer.global_step)
        log_artifacts(logger, files)
        finish(logger, system, "FINISHED")
    where = f"MLflow run {logger.run_id} in {cfg.logger.tracking_uri}" if logger is not None else "no MLflow run"
    print(
        f"trained {trainer.current_epoch} epochs: best checkpoint {best_path or '-'}; "
        f"val_loss {summary.get('val_loss', float('nan')):.6g}, val_mae {summary.get('val_mae', float('nan')):.6g}\n"
        f"  outputs in {out_dir} (metrics.json, config.yaml, plots/); {where}",
        flush=True,
    )
    return summary
