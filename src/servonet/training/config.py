"""Typed Hydra schema of ``servonet-train`` (root of ``conf/train.yaml``).

Registered by :func:`register` as ``train_schema``. ``trainer``, ``logger`` and
``callbacks`` stay untyped ``_target_`` dicts (Lightning's own classes check them
when instantiated); everything else is typed, so a mistyped key fails at
composition.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.data.config import DataConfig
from servonet.models.config import ModelConfig
from servonet.paths import PathsConfig

__all__ = ["OptimConfig", "PlotConfig", "TrainConfig", "register"]


@dataclass
class OptimConfig:
    """Adam and its ReduceLROnPlateau schedule (thesis §4.2.2–4.2.3).

    Attributes:
        lr: Adam learning rate.
        plateau_factor: factor applied to the learning rate on a ``val_loss`` plateau.
        plateau_patience: epochs without ``val_loss`` improvement before a reduction.
        min_lr: floor of the learning rate.
    """

    lr: float = MISSING
    plateau_factor: float = MISSING
    plateau_patience: int = MISSING
    min_lr: float = MISSING


@dataclass
class PlotConfig:
    """Run artefact plots.

    Attributes:
        enabled: draw the learning curves and the predicted-vs-label scatter.
        scatter_max_points: most validation samples drawn per predicted-vs-label panel.
        dpi: PNG resolution.
    """

    enabled: bool = MISSING
    scatter_max_points: int = MISSING
    dpi: int = MISSING


@dataclass
class TrainConfig:
    """Root of ``servonet-train``.

    Attributes:
        data: the DataModule (``conf/data``, owned by the data stage).
        model: the CNN (``conf/model``).
        optim: optimizer and schedule.
        trainer: ``lightning.Trainer`` ``_target_`` node (``conf/trainer``).
        logger: ``MLFlowLogger`` ``_target_`` node (``conf/logger``); null = no tracking.
            ``experiment_name: null`` → ``servonet-<dataset kind>``;
            ``artifact_location: null`` → ``<folder of the sqlite file>/mlartifacts``.
        callbacks: name → Lightning callback ``_target_`` node (``conf/callbacks``).
        seed: ``lightning.seed_everything`` seed (weights, shuffling, dropout, workers).
        torch_threads: CPU intra-op threads (``torch.set_num_threads``); null = torch's default.
        ckpt_path: a ``.ckpt`` to resume from (epoch, optimizer, schedule, callbacks); null = fresh.
        out_dir: folder for checkpoints, plots and the resolved config; null = the
            Hydra job's output folder (``runs/hydra/...``).
        tags: extra MLflow run tags, logged as given (servonet's own are ``servonet.*``,
            :func:`servonet.tracking.run_tags`).
        system_metrics_s: sampling period of MLflow's system metrics (CPU, memory, disk,
            network; ``system/*``) on the training run, s; null = off.
        plots: artefact plot settings.
        paths: where servonet writes (``conf/paths``).
    """

    data: DataConfig = MISSING
    model: ModelConfig = MISSING
    optim: OptimConfig = field(default_factory=OptimConfig)
    trainer: Any = MISSING
    logger: Any = None
    callbacks: dict[str, Any] = field(default_factory=dict)
    seed: int = MISSING
    torch_threads: int | None = None
    ckpt_path: str | None = None
    out_dir: str | None = None
    tags: dict[str, str] = field(default_factory=dict)
    system_metrics_s: float | None = 10.0
    plots: PlotConfig = field(default_factory=PlotConfig)
    paths: PathsConfig = MISSING


def register(cs: ConfigStore) -> None:
    """Stores the model and train schemas in Hydra's ConfigStore."""
    from servonet.models import config as model_config

    model_config.register(cs)
    cs.store(name="train_schema", node=TrainConfig)
