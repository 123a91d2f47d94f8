"""Dice jittered about their cell centres (issue 11): the plan, the poses checked, the labels of a scan."""

from __future__ import annotations

from typing import cast

import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import collect_tiny, compose_app
from servonet.config_utils import validate_config
from servonet.data.collect import plan_of
from servonet.data.config import GridConfig
from servonet.data.format import POSE_COLUMNS
from servonet.data.grid import cell_center_mm, grid_targets, make_plan
from servonet.data.offset import offset_labels
from servonet.data.resume import collection_config
from servonet.errors import ConfigError
from servonet.workspace import table_floor


def _plan(*overrides: str) -> tuple[GridConfig, list]:
    cfg = compose_app("collect", ["grid=coarse", "blank_fraction=0.1", "die_yaw_jitter_deg=5", *overrides])
    grid = cast(GridConfig, OmegaConf.to_object(cfg.grid))
    return grid, plan_of(cfg, grid)


def test_jitter_spreads_the_dice_over_their_cells_and_leaves_every_other_draw_alone():
    grid, plain = _plan()
    _, jittered = _plan("die_xy_jitter_mm=5")
    centres = np.array([cell_center_mm(grid, t.cell_row, t.cell_col) for t in jittered])
    np.testing.assert_array_equal([[t.die_x_mm, t.die_y_mm] for t in plain], centres)  # 0: the centres, as before
    d = np.array([[t.die_x_mm, t.die_y_mm] for t in jittered]) - centres
    # uniform in +-5 mm in x and y (57 trajectories: the std of U(-5, 5) is 2.89 mm)
    assert np.abs(d).max() <= 5.0 and np.all(d.std(axis=0) > 2.0) and np.all(np.abs(d.mean(axis=0)) < 1.2)
    xs = np.array([t.die_x_mm for t in jittered])
    assert xs.min() < 237.0 and xs.max() > 273.0  # the outer rows reach toward the region's edges 235 / 275
    # its own generator: yaw jitter, blanks and world seeds are those of the plan without it
    keys = [(t.cell_row, t.cell_col, t.blank, t.die_yaw_deg, t.world_seed) for t in plain]
    assert [(t.cell_row, t.cell_col, t.blank, t.die_yaw_deg, t.world_seed) for t in jittered] == keys
    assert _plan("die_xy_jitter_mm=5")[1] == jittered  # deterministic in the seed
    assert _plan("die_xy_jitter_mm=5", "seed=1")[1] != jittered


def test_jitter_is_validated_and_kept_out_of_the_fingerprint_at_zero():
    off = compose_app("collect", ["grid=coarse", "out=/tmp/x"])
    assert "die_xy_jitter_mm" not in collection_config(off)  # folders from before the key keep their fingerprint
    on = compose_app("collect", ["grid=coarse", "die_xy_jitter_mm=2.5", "out=/tmp/x"])
    assert collection_config(on)["die_xy_jitter_mm"] == 2.5
    with pytest.raises(ConfigError, match="die_xy_jitter_mm"):  # past half the 10 mm pitch: into the next cell
        validate_config(compose_app("collect", ["grid=coarse", "die_xy_jitter_mm=5.5", "out=/tmp/x"]))
    grid = _plan()[0]
    with pytest.raises(ConfigError, match="die_xy_jitter_mm"):
        make_plan(grid, 0, 0.0, 0.0, 0.0, die_xy_jitter_mm=-1.0)


def test_the_workspace_checks_see_each_jittered_hover():
    cfg = compose_app("collect", ["grid=coarse", "die_xy_jitter_mm=5", "out=/tmp/x"])
    grid = cast(GridConfig, OmegaConf.to_object(cfg.grid))
    plan = plan_of(cfg, grid)
    targets = grid_targets(grid, table_floor(OmegaConf.to_object(cfg.workspace)), plan)
    hovers = [t for t in targets if "hover" in t.label]
    assert len(hovers) == len(plan)
    np.testing.assert_allclose([h.pose[:2] for h in hovers], [[t.die_x_mm, t.die_y_mm] for t in plan])
    assert f"over [{plan[0].die_x_mm:.1f}, {plan[0].die_y_mm:.1f}]" in hovers[0].label


@pytest.mark.slow  # a real (2-cell) collection
def test_a_jittered_scan_places_each_die_and_arrives_over_it(tmp_path, monkeypatch):
    from servonet.data.check import load_dataset
    from servonet.sim.world import SimWorld

    placed: list[tuple[float, float]] = []
    place = SimWorld.place_die

    def spy(self, x_mm, y_mm, yaw_deg=0.0):
        placed.append((x_mm, y_mm))
        place(self, x_mm, y_mm, yaw_deg)

    monkeypatch.setattr(SimWorld, "place_die", spy)
    overrides = ["grid=refine", "grid.rows=1", "grid.cols=2", "grid.speed_mm_s=20", "die_xy_jitter_mm=0.5"]
    out = collect_tiny(tmp_path / "jit", [*overrides, "workers=1", "progress=false", "fsync=false"])
    meta, table = load_dataset(out)
    pose = np.stack([table.floats[c] for c in POSE_COLUMNS], axis=1)
    offsets = offset_labels(meta, table, out)
    for traj in meta["trajectories"]:
        die = (traj["die_x_mm"], traj["die_y_mm"])
        centre = cell_center_mm(GridConfig(**meta["grid"]), traj["cell_row"], traj["cell_col"])
        assert 0.05 < float(np.hypot(die[0] - centre[0], die[1] - centre[1])) <= 0.5 * np.sqrt(2)
        assert die in placed  # the sim put the die where the plan says
        idx = np.flatnonzero(table.ints["trajectory"] == traj["trajectory"])
        np.testing.assert_allclose(pose[idx[-1], :2], die, atol=0.05)  # the MoveLin ends over the die, not the centre
        # offset labels point at the die: the first row's is die - start, the last ~0
        np.testing.assert_allclose(offsets[idx[0], :2], np.subtract(die, pose[idx[0], :2]), atol=1e-9)
        assert np.abs(offsets[idx[-1], :3]).max() < 0.05
        # direction labels point along the line to the die (lateral part of the unit label)
        lateral = np.subtract(die, pose[idx[0], :2])
        labels = table.labels[idx[len(idx) // 2], :2]
        cos = labels @ lateral / (np.linalg.norm(labels) * np.linalg.norm(lateral))
        assert cos > 0.999
