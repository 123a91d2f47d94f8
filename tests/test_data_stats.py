"""`servonet-data stats`: counts per cell, label distributions, contact sheet."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from servonet.data.check import load_dataset
from servonet.data.config import StatsConfig
from servonet.data.stats import write_stats

pytestmark = pytest.mark.slow  # every test here uses a heavy fixture (the fast lane skips the module)


def test_stats_outputs(tiny_coarse_dataset, tmp_path):
    cfg = StatsConfig(sheet_trajectories=8, sheet_frames=5, thumb_hw=[60, 80])
    stats = write_stats(tiny_coarse_dataset, tmp_path, cfg)
    _, table = load_dataset(tiny_coarse_dataset)
    assert stats["n_frames"] == len(table) and stats["n_trajectories"] == 4
    assert [(c["cell_row"], c["cell_col"]) for c in stats["cells"]] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert sum(c["frames"] for c in stats["cells"]) == len(table)
    assert all(c["trajectories"] == 1 for c in stats["cells"])
    # descending approach: v_task_3 near -1 throughout, angular parts zero
    assert stats["labels"]["v_task_3"]["max"] < -0.99 and stats["labels"]["v_task_5"]["zero_fraction"] == 1.0
    np.testing.assert_allclose(stats["labels"]["v_task_1"]["mean"], table.labels[:, 0].mean(), atol=1e-6)
    assert json.loads((tmp_path / "stats.json").read_text())["n_frames"] == len(table)
    sheet = cv2.imread(str(tmp_path / "contact_sheet.png"))
    assert sheet.shape == (4 * 60, 5 * 80, 3) and sheet.std() > 5
    assert (tmp_path / "labels_hist.png").stat().st_size > 1000 and (tmp_path / "cells.png").exists()
