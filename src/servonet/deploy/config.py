"""Typed settings of ``servonet-export`` (root of ``conf/export.yaml``)."""

from __future__ import annotations

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from servonet.paths import PathsConfig
from servonet.validation import check_range

__all__ = ["ParityConfig", "PresenceConfig", "RegistryConfig", "ExportConfig", "register"]


@dataclass
class ParityConfig:
    """PyTorch vs onnxruntime vs TorchScript check on real dataset frames.

    Attributes:
        dataset: dataset folder whose frames are used; null = the first
            ``data.paths`` entry of the training run's ``config.yaml``.
        frames: number of frames (evenly spread over the dataset).
        tolerance: largest accepted max-abs difference of the raw outputs.
    """

    dataset: str | None = None
    frames: int = 16
    tolerance: float = 1e-4


@dataclass
class PresenceConfig:
    """The measured "no target, no motion" gate (:mod:`servonet.deploy.presence`).

    Attributes:
        enabled: measure it (on the training run's datasets, or ``parity.dataset``).
        frames: at most this many blank and this many die frames.
        die_above_z_mm: a coarse policy's die frames count above this TCP height, mm:
            the coarse net's range, ``control.switching.refine_below_mm`` (a refine
            policy counts all its frames).
        die_quantile: the quantile of the die-frame norms the gate keeps clear of.
        seed: frame sampling seed.
    """

    enabled: bool = True
    frames: int = 300
    die_above_z_mm: float = 40.0
    die_quantile: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        check_range(self, "frames", 1)
        check_range(self, "die_quantile", 0.0, 0.5, lo_open=True)


@dataclass
class RegistryConfig:
    """MLflow model registry.

    Attributes:
        alias: alias set on the new version (``models:/servonet-<role>@<alias>``).
        tracking_uri: MLflow tracking URI (``${paths.mlflow_uri}``).
        experiment: experiment of the export run when the training run is not in this store.
    """

    alias: str = "champion"
    tracking_uri: str = MISSING
    experiment: str = "servonet-export"


@dataclass
class ExportConfig:
    """``servonet-export checkpoint=... out=DIR``.

    Attributes:
        checkpoint: Lightning ``.ckpt`` of a :class:`servonet.models.VelocityRegressor`.
        out: output folder (``model.onnx``, ``model.ts``, ``policy.json``).
        role: ``coarse`` | ``refine``; null = the training dataset's ``kind``.
        run_id: training MLflow run id; null = from the run's ``metrics.json``.
        opset: ONNX opset (>= 17; 18 is the exporter's native one).
        threads: onnxruntime intra-op threads for the parity run.
        log_model: log the policy as an MLflow ``onnx`` model of its training run
            (signature, input example, policy.json, metrics and dataset linked) in
            ``registry.tracking_uri``.
        register: also register that model as a new version of ``servonet-<role>``
            with ``registry.alias`` (implies ``log_model``).
        parity: the parity check.
        presence: the measured presence gate.
        registry: MLflow registry settings.
        paths: where servonet writes (``conf/paths``).
    """

    checkpoint: str = MISSING
    out: str = MISSING
    role: str | None = None
    run_id: str | None = None
    opset: int = 18
    threads: int = 1
    log_model: bool = True
    register: bool = False
    parity: ParityConfig = field(default_factory=ParityConfig)
    presence: PresenceConfig = field(default_factory=PresenceConfig)
    registry: RegistryConfig = field(default_factory=RegistryConfig)
    paths: PathsConfig = MISSING


def register(cs: ConfigStore) -> None:
    """Stores ``export_schema``."""
    cs.store(name="export_schema", node=ExportConfig)
