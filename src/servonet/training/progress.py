"""Training progress as plain lines when stdout is not a terminal (CI, ``| tee log``, a batch job).

Lightning's rich bar draws nothing useful into a pipe; :class:`ProgressLines` prints one
line per finished epoch (losses and MAE) and, inside a long epoch, one every
``interval_s`` seconds (batch count). On a terminal it stays quiet: the bar shows the same.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import lightning as L

__all__ = ["ProgressLines"]

_SHOWN = ("train_loss", "val_loss", "val_mae")


class ProgressLines(L.Callback):
    """One line per epoch and one every ``interval_s`` within an epoch, rank 0 only.

    Args:
        interval_s: period of the within-epoch lines, s.
        when_piped_only: stay quiet when stdout is a terminal (the progress bar shows the same).
    """

    def __init__(self, interval_s: float = 30.0, when_piped_only: bool = True):
        self.interval_s = float(interval_s)
        self.when_piped_only = when_piped_only
        self._t0 = self._last = 0.0

    def _on(self, trainer: L.Trainer) -> bool:
        return trainer.is_global_zero and not (self.when_piped_only and sys.stdout.isatty())

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        """Starts the clock."""
        self._t0 = self._last = time.monotonic()

    def on_train_batch_end(
        self, trainer: L.Trainer, pl_module: L.LightningModule, outputs: Any, batch: Any, batch_idx: int
    ) -> None:
        """A line every ``interval_s`` inside an epoch."""
        now = time.monotonic()
        if self._on(trainer) and now - self._last >= self.interval_s:
            self._last = now
            total = trainer.num_training_batches
            print(f"epoch {trainer.current_epoch} batch {batch_idx + 1}/{total} ({now - self._t0:.0f} s)", flush=True)

    def on_train_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        """The epoch's line: losses and MAE (validation ran inside the epoch)."""
        if not self._on(trainer):
            return
        self._last = time.monotonic()
        values = {k: float(v) for k, v in trainer.callback_metrics.items() if k in _SHOWN}
        shown = "  ".join(f"{k} {values[k]:.5g}" for k in _SHOWN if k in values)
        print(
            f"epoch {trainer.current_epoch + 1}/{trainer.max_epochs}  {shown}  ({self._last - self._t0:.0f} s)",
            flush=True,
        )
