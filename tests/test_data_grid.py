"""Grid geometry, plan and collect-config composition (thesis §4.1.2, §6.1–6.2)."""

from __future__ import annotations

from typing import cast

import numpy as np
import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from conftest import compose_app
from servonet.data.config import GridConfig
from servonet.data.grid import arrival_pose, cell_center_mm, make_plan


def _grid(name: str) -> GridConfig:
    cfg = compose_app("collect", [f"grid={name}"])
    return cast(GridConfig, OmegaConf.to_object(cfg.grid))


def test_coarse_grid_matches_thesis():
    g = _grid("coarse")
    assert (g.kind, g.rows, g.cols, g.step_mm, g.speed_mm_s) == ("coarse", 4, 13, 10.0, 15.0)
    assert g.base_pose == [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]
    assert (g.z_arrival_mm, g.eta_linear_mm_s, g.eta_angular_deg_s) == (17.0, 0.01, 0.1)
    assert g.log_period_s == pytest.approx(1 / 30)
    centres = np.array([cell_center_mm(g, r, c) for r in range(g.rows) for c in range(g.cols)])
    assert sorted(set(centres[:, 0])) == [240.0, 250.0, 260.0, 270.0]
    assert sorted(set(centres[:, 1])) == [float(y) for y in range(-60, 61, 10)]
    # the thesis's 40 x 130 mm region, centred on (255, 0) inside the real arm's reach (thesis: (230, 0))
    assert centres.mean(axis=0) == pytest.approx([255.0, 0.0])
    assert np.ptp(centres[:, 0]) + g.step_mm == 40.0 and np.ptp(centres[:, 1]) + g.step_mm == 130.0


def test_refine_grid_matches_thesis():
    g = _grid("refine")
    assert (g.rows, g.cols, g.step_mm, g.speed_mm_s, g.base_pose[2]) == (10, 10, 1.0, 5.0, 40.0)
    x0, y0 = cell_center_mm(g, 0, 0)
    x9, y9 = cell_center_mm(g, 9, 9)
    assert (x0, y0, x9, y9) == (250.5, -4.5, 259.5, 4.5)
    np.testing.assert_allclose(arrival_pose(g, 9, 0), [259.5, -4.5, 17.0, 0.0, 90.0, 0.0])


def test_plan_is_scan_line_deterministic_and_adds_blanks():
    g = _grid("coarse")
    plan = make_plan(g, seed=3, die_yaw_deg=0.0, die_yaw_jitter_deg=5.0, blank_fraction=0.1)
    cells = [(t.cell_row, t.cell_col) for t in plan if not t.blank]
    # down a column (rows 0..3), then the next column
    assert cells[:5] == [(0, 0), (1, 0), (2, 0), (3, 0), (0, 1)]
    assert len(cells) == 52 and len(set(cells)) == 52
    blanks = [t for t in plan if t.blank]
    assert len(blanks) == 5 and all(t.trajectory >= 52 for t in blanks)
    assert [t.trajectory for t in plan] == list(range(57))
    yaws = np.array([t.die_yaw_deg for t in plan])
    assert np.all(np.abs(yaws) <= 5.0) and np.std(yaws) > 1.0
    again = make_plan(g, seed=3, die_yaw_deg=0.0, die_yaw_jitter_deg=5.0, blank_fraction=0.1)
    assert again == plan
    assert make_plan(g, seed=4, die_yaw_deg=0.0, die_yaw_jitter_deg=5.0, blank_fraction=0.1) != plan


def test_collect_config_rejects_mistyped_keys():
    cfg = compose_app("collect", ["grid=refine", "grid.rows=2", "out=/tmp/x"])
    assert cfg.grid.rows == 2 and cfg.grid.kind == "refine" and cfg.robot.kind == "sim"
    with pytest.raises(ConfigCompositionException):
        compose_app("collect", ["grid.row=2"])
    with pytest.raises(ConfigCompositionException):
        compose_app("collect", ["blank_fractoin=0.1"])
    data = compose_app("data_tools", ["cmd=check", "dir=/tmp/x"])
    assert data.decode is True
