"""The Lightning training module of :class:`VelocityCNN` (thesis §4.2)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import lightning as L
import torch
import torch.nn.functional as F
from lightning.pytorch.utilities.types import OptimizerLRSchedulerConfig
from omegaconf import DictConfig, ListConfig, OmegaConf
from torchmetrics import MeanMetric

from servonet.heads import OFFSET, split_model
from servonet.models.cnn import OUTPUT_DIM, VelocityCNN
from servonet.models.metrics import linear_direction_angle_deg, offset_error_mm

__all__ = ["VelocityRegressor"]


def _plain(value: Any) -> Any:
    """OmegaConf containers -> plain dicts/lists, so checkpoints unpickle with weights_only=True."""
    if isinstance(value, (DictConfig, ListConfig)):
        return OmegaConf.to_container(value, resolve=True)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


class VelocityRegressor(L.LightningModule):
    """MSE regression of the 6-D head output (:mod:`servonet.heads`) from one RGB frame.

    Logs per epoch ``{train,val}_loss`` (MSE; for an offset head with ``offset_near_mm`` the
    height-weighted MSE it trains on), ``{train,val}_mae`` and
    ``{train,val}_mae_v1 … _v6`` (per-component MAE, network units), and
    ``val_lin_angle_deg`` (mean angle between predicted and labelled linear
    direction, deg, rows with a non-zero linear label; for the offset head the
    direction of the offset); the offset head also logs ``val_offset_error_mm``
    (mean Euclidean error of the linear offset, mm). Adam with
    ReduceLROnPlateau on ``val_loss``.

    Args:
        model: :class:`servonet.models.ModelConfig` fields (conv_filters,
            kernel_size, dense_units, dropout, head and its scales) as a plain dict.
        input_hw: network input ``[H, W]`` px (``data.image_hw``).
        optim: :class:`servonet.training.OptimConfig` fields (lr, plateau_factor,
            plateau_patience, min_lr) as a plain dict.

    The three arguments are the checkpoint's ``hyper_parameters`` (plain dicts and
    lists only), so ``VelocityRegressor.load_from_checkpoint(path)`` or
    ``VelocityCNN(**split_model(hp["model"])[0], input_hw=hp["input_hw"])`` rebuild the network.
    """

    def __init__(self, model: Mapping[str, Any], input_hw: Sequence[int], optim: Mapping[str, Any]):
        super().__init__()
        model, input_hw, optim = _plain(model), [int(v) for v in _plain(input_hw)], _plain(optim)
        self.save_hyperparameters({"model": model, "input_hw": input_hw, "optim": optim}, logger=False)
        arch, self.head = split_model(model)
        near = model.get("offset_near_mm")
        self.near_mm = None if near is None or self.head.kind != OFFSET else float(near)
        self.net = VelocityCNN(**arch, input_hw=input_hw)
        self.val_lin_angle = MeanMetric()
        self.val_offset_error = MeanMetric()

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) float RGB in [0, 1] -> (B, 6)."""
        return self.net(images)

    def _step(self, batch: tuple[torch.Tensor, torch.Tensor], stage: str) -> tuple[torch.Tensor, torch.Tensor]:
        images, labels = batch
        pred = self(images)
        loss = F.mse_loss(pred, labels) if self.near_mm is None else self._near_weighted_mse(pred, labels)
        abs_err = (pred - labels).abs().mean(dim=0)
        metrics = {f"{stage}_loss": loss, f"{stage}_mae": abs_err.mean()}
        metrics |= {f"{stage}_mae_v{k + 1}": abs_err[k] for k in range(OUTPUT_DIM)}
        shown = (f"{stage}_loss", f"{stage}_mae")  # on the progress bar; the per-component MAEs only logged
        for prog_bar in (True, False):
            self.log_dict(
                {k: v for k, v in metrics.items() if (k in shown) == prog_bar},
                on_step=False,
                on_epoch=True,
                batch_size=images.shape[0],
                sync_dist=True,
                prog_bar=prog_bar,
            )
        return loss, pred

    def _near_weighted_mse(self, pred: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """The offset head's MSE with each row weighted by ``(c / (|dz| + c))²`` (``model.offset_near_mm``)."""
        assert self.near_mm is not None
        dz_mm = labels[:, 2].abs() * self.head.offset_scale_mm
        w = (self.near_mm / (dz_mm + self.near_mm)) ** 2
        return (w[:, None] * (pred - labels) ** 2).mean(dim=1).sum() / w.sum()

    def training_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> torch.Tensor:
        """MSE of one batch; logs the train metrics."""
        return self._step(batch, "train")[0]

    def validation_step(self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int) -> None:
        """Logs the val metrics of one batch."""
        _, pred = self._step(batch, "val")
        angles = linear_direction_angle_deg(pred, batch[1])
        if angles.numel():
            self.val_lin_angle.update(angles)
            self.log("val_lin_angle_deg", self.val_lin_angle, on_step=False, on_epoch=True)
        if self.head.kind == OFFSET:
            self.val_offset_error.update(offset_error_mm(pred, batch[1], self.head.offset_scale_mm))
            self.log("val_offset_error_mm", self.val_offset_error, on_step=False, on_epoch=True)

    def predict_step(
        self, batch: tuple[torch.Tensor, torch.Tensor], batch_idx: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(predictions, labels) of one batch, both (B, 6)."""
        images, labels = batch
        return self(images), labels

    def configure_optimizers(self) -> OptimizerLRSchedulerConfig:
        """Adam (thesis: lr 1e-3) and ReduceLROnPlateau on ``val_loss``."""
        optim = self.hparams["optim"]
        optimizer = torch.optim.Adam(self.parameters(), lr=float(optim["lr"]))
        scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(
            optimizer,
            mode="min",
            factor=float(optim["plateau_factor"]),
            patience=int(optim["plateau_patience"]),
            min_lr=float(optim["min_lr"]),
        )
        return {
            "optimizer": optimizer,
            "lr_scheduler": {"scheduler": scheduler, "monitor": "val_loss", "interval": "epoch"},
        }
