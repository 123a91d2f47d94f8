"""A trained checkpoint as export reads it: the network and the run record beside it.

:func:`load_network` rebuilds the eval-mode :class:`servonet.models.VelocityCNN` from a
VelocityRegressor checkpoint's hyper-parameters (the architecture; the head's keys are
not the network's, :func:`servonet.heads.split_model`); :func:`training_record` reads what
``servonet-train`` left next to it (``metrics.json``, ``config.yaml``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from servonet.errors import ExportError
from servonet.heads import split_model
from servonet.models import VelocityCNN, load_checkpoint

__all__ = ["load_network", "training_record"]

_NET_PREFIX = "net."


def load_network(checkpoint: str | Path) -> tuple[VelocityCNN, dict]:
    """Rebuilds the eval-mode network of a VelocityRegressor checkpoint.

    Returns:
        ``(net, hyper_parameters)``; ``hyper_parameters`` holds ``model`` and ``input_hw``.

    Raises:
        ExportError: missing file, not weights-only loadable, or without the
            ``model`` / ``input_hw`` hyper-parameters.
    """
    path = Path(checkpoint)
    ckpt = load_checkpoint(path, ExportError)
    hp = ckpt.get("hyper_parameters") or {}
    if "model" not in hp or "input_hw" not in hp:
        raise ExportError(
            f"checkpoint={path}: hyper_parameters lack 'model'/'input_hw' (got {sorted(hp)}); "
            "is it a servonet-train VelocityRegressor checkpoint?"
        )
    net = VelocityCNN(**split_model(hp["model"])[0], input_hw=hp["input_hw"])
    state = {k[len(_NET_PREFIX) :]: v for k, v in ckpt["state_dict"].items() if k.startswith(_NET_PREFIX)}
    try:
        net.load_state_dict(state)
    except RuntimeError as exc:
        raise ExportError(f"checkpoint={path}: weights do not fit the recorded architecture ({exc})") from None
    return net.eval(), hp


def training_record(checkpoint: str | Path) -> dict:
    """What the training run left next to the checkpoint (``<out_dir>/metrics.json``, ``config.yaml``).

    Returns:
        ``{"run_id", "dataset_hash", "kind", "arrival_z_mm", "yaw", "val_metrics", "dataset_paths"}`` with
        None where unknown (``arrival_z_mm``: the offset head's z_a, recorded by training; ``yaw``: the
        data was collected with rotation, False when not recorded).
    """
    run_dir = Path(checkpoint).resolve().parent.parent
    rec: dict[str, Any] = {
        "run_id": None,
        "dataset_hash": None,
        "kind": None,
        "arrival_z_mm": None,
        "yaw": False,
        "val_metrics": {},
        "dataset_paths": [],
    }
    metrics = run_dir / "metrics.json"
    if metrics.is_file():
        data = json.loads(metrics.read_text())
        meta = data.get("meta") or {}
        rec.update(
            run_id=data.get("mlflow_run_id"),
            dataset_hash=meta.get("dataset_hash"),
            kind=meta.get("kind"),
            arrival_z_mm=meta.get("arrival_z_mm"),
            yaw=bool(meta.get("yaw", False)),
            val_metrics=data.get("val") or {},
        )
    config = run_dir / "config.yaml"
    if config.is_file():
        from omegaconf import OmegaConf

        cfg = OmegaConf.load(config)
        rec["dataset_paths"] = [str(p) for p in OmegaConf.select(cfg, "data.paths", default=[]) or []]
    return rec
