"""Dataset summaries (``servonet-data stats``).

Counts per cell, label distributions, and a contact sheet of sample frames.
Reads the dataset; writes only to ``out_dir``.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from servonet.data.check import LabelTable, load_dataset
from servonet.data.config import StatsConfig
from servonet.data.format import FRAMES_DIR, LABEL_COLUMNS
from servonet.data.image import decode_png

__all__ = ["dataset_stats", "write_stats"]


def dataset_stats(meta: dict, table: LabelTable) -> dict:
    """Counts and label statistics of a parsed dataset.

    Returns:
        ``{"n_frames", "n_trajectories", "n_blank_frames", "cells": [{cell_row,
        cell_col, trajectories, frames}], "labels": {v_task_i: {mean, std, min,
        max, zero_fraction}}, "linear_norm_zero_fraction", "angular_norm_zero_fraction"}``.
    """
    rows, cols, traj = table.ints["cell_row"], table.ints["cell_col"], table.ints["trajectory"]
    cells = []
    for r, c in sorted(set(zip(rows.tolist(), cols.tolist(), strict=True))):
        sel = (rows == r) & (cols == c)
        cells.append(
            {"cell_row": r, "cell_col": c, "trajectories": len(np.unique(traj[sel])), "frames": int(sel.sum())}
        )
    lab = table.labels.astype(float)
    labels = {
        name: {
            "mean": float(lab[:, i].mean()),
            "std": float(lab[:, i].std()),
            "min": float(lab[:, i].min()),
            "max": float(lab[:, i].max()),
            "zero_fraction": float(np.mean(lab[:, i] == 0)),
        }
        for i, name in enumerate(LABEL_COLUMNS)
    }
    return {
        "kind": meta.get("kind"),
        "n_frames": len(table),
        "n_trajectories": len(np.unique(traj)),
        "n_blank_frames": int(table.ints["blank"].sum()),
        "cells": cells,
        "labels": labels,
        "linear_norm_zero_fraction": float(np.mean(np.linalg.norm(lab[:, :3], axis=1) == 0)),
        "angular_norm_zero_fraction": float(np.mean(np.linalg.norm(lab[:, 3:], axis=1) == 0)),
    }


def _contact_sheet(folder: Path, table: LabelTable, cfg: StatsConfig) -> np.ndarray:
    """RGB uint8 grid: one row per sampled trajectory, frames evenly spread along it."""
    traj = table.ints["trajectory"]
    keys = np.unique(traj)
    picked = keys[np.linspace(0, len(keys) - 1, min(cfg.sheet_trajectories, len(keys))).round().astype(int)]
    th, tw = int(cfg.thumb_hw[0]), int(cfg.thumb_hw[1])
    sheet = np.zeros((len(picked) * th, cfg.sheet_frames * tw, 3), np.uint8)
    for i, k in enumerate(picked):
        idx = np.flatnonzero(traj == k)
        for j, s in enumerate(idx[np.linspace(0, len(idx) - 1, cfg.sheet_frames).round().astype(int)]):
            path = Path(folder) / FRAMES_DIR / table.names[s]
            img = cv2.resize(decode_png(path.read_bytes(), str(path)), (tw, th), interpolation=cv2.INTER_AREA)
            cv2.putText(
                img,
                f"t{k} {table.names[s][6:12]}",
                (3, 12),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.35,
                (255, 255, 0),
                1,
                cv2.LINE_AA,
            )
            sheet[i * th : (i + 1) * th, j * tw : (j + 1) * tw] = img
    return sheet


def write_stats(folder: Path, out_dir: Path, cfg: StatsConfig) -> dict:
    """Writes the summaries of the dataset ``folder`` into ``out_dir``; returns the stats dict.

    Validates ``folder`` (headers only), then writes ``stats.json``, ``labels_hist.png``,
    ``cells.png`` and ``contact_sheet.png``.
    """
    folder, out_dir = Path(folder), Path(out_dir)
    meta, table = load_dataset(folder)
    stats = dataset_stats(meta, table)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "stats.json").write_text(json.dumps(stats, indent=2) + "\n", encoding="utf-8")

    fig, axes = plt.subplots(2, 3, figsize=(11, 6), constrained_layout=True)
    for i, ax in enumerate(axes.flat):
        ax.hist(table.labels[:, i], bins=cfg.bins, range=(-1, 1), color="tab:blue")
        ax.set_title(LABEL_COLUMNS[i])
        ax.set_yscale("log")
    fig.suptitle(f"{folder.name}: label distributions ({len(table)} frames)")
    fig.savefig(out_dir / "labels_hist.png", dpi=100)
    plt.close(fig)

    grid = np.zeros((max(c["cell_row"] for c in stats["cells"]) + 1, max(c["cell_col"] for c in stats["cells"]) + 1))
    for c in stats["cells"]:
        grid[c["cell_row"], c["cell_col"]] = c["frames"]
    fig, ax = plt.subplots(figsize=(max(4, grid.shape[1] * 0.6), max(3, grid.shape[0] * 0.6)), constrained_layout=True)
    im = ax.imshow(grid, cmap="viridis")
    ax.set_xlabel("cell_col (base y)")
    ax.set_ylabel("cell_row (base x)")
    ax.set_title("frames per cell")
    fig.colorbar(im, ax=ax)
    fig.savefig(out_dir / "cells.png", dpi=100)
    plt.close(fig)

    sheet = _contact_sheet(folder, table, cfg)
    cv2.imwrite(str(out_dir / "contact_sheet.png"), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    return stats
