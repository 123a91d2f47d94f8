"""Run artefact plots: per-component MAE learning curves and predicted-vs-label scatter."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from servonet.models.cnn import OUTPUT_DIM

__all__ = ["plot_learning_curves", "plot_predictions"]


def plot_learning_curves(rows: Sequence[dict[str, float]], path: Path, dpi: int) -> Path:
    """Per-component MAE per epoch, train solid and validation dashed (thesis Fig. 6.2/6.4).

    Args:
        rows: :attr:`servonet.training.EpochHistory.rows`.
        path: PNG to write.
        dpi: resolution.

    Returns:
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(8, 4.8))
    colors = [plt.get_cmap("tab10")(k) for k in range(10)]
    for k in range(OUTPUT_DIM):
        for stage, style in (("train", "-"), ("val", "--")):
            key = f"{stage}_mae_v{k + 1}"
            pts = [(r["epoch"], r[key]) for r in rows if key in r]
            if pts:
                epochs, values = zip(*pts, strict=True)
                ax.plot(epochs, values, style, color=colors[k], label=f"v{k + 1} {stage}")
    ax.set_xlabel("epoch")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("MAE (label units)")
    ax.set_yscale("log")
    ax.set_title("Component-wise MAE (train solid, validation dashed)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(ncol=2, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def plot_predictions(pred: np.ndarray, label: np.ndarray, path: Path, dpi: int, max_points: int) -> Path:
    """Predicted vs labelled value per component on the validation set, with y = x.

    Args:
        pred: (N, 6) network outputs.
        label: (N, 6) labels.
        path: PNG to write.
        dpi: resolution.
        max_points: most samples drawn (evenly strided).

    Returns:
        ``path``.
    """
    stride = max(1, int(np.ceil(len(pred) / max_points)))
    pred, label = pred[::stride], label[::stride]
    fig, axes = plt.subplots(2, 3, figsize=(10, 6.4))
    for k, ax in enumerate(axes.flat):
        ax.scatter(label[:, k], pred[:, k], s=4, alpha=0.5)
        lo = float(min(label[:, k].min(), pred[:, k].min(), -1e-3))
        hi = float(max(label[:, k].max(), pred[:, k].max(), 1e-3))
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        mae = float(np.abs(pred[:, k] - label[:, k]).mean())
        ax.set_title(f"v{k + 1}  MAE {mae:.4f}", fontsize=9)
        ax.set_xlabel("label")
        ax.set_ylabel("predicted")
    fig.suptitle("Validation set: predicted vs label")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
