"""Per-epoch metric history, for the learning-curve plot."""

from __future__ import annotations

import lightning as L

__all__ = ["EpochHistory"]


class EpochHistory(L.Callback):
    """Records every epoch-level ``train_*``/``val_*`` metric once per training epoch.

    Attributes:
        rows: one dict per finished epoch: ``{"epoch": int, "<metric>": float, ...}``.
    """

    def __init__(self) -> None:
        self.rows: list[dict[str, float]] = []

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        """Stores the epoch's aggregated metrics (validation ran inside the epoch)."""
        row: dict[str, float] = {"epoch": trainer.current_epoch}
        for key, value in trainer.callback_metrics.items():
            if key.startswith(("train_", "val_")):
                row[key] = float(value)
        self.rows.append(row)
