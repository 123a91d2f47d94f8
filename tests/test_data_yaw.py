"""Collection with rotation (issue 12): the plan's yaws, the turned poses, the labels of a turning scan."""

from __future__ import annotations

from typing import cast

import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import collect_tiny, compose_app
from servonet.data.collect import plan_of
from servonet.data.config import GridConfig
from servonet.data.format import POSE_COLUMNS, TWIST_COLUMNS
from servonet.data.grid import arrival_pose, grid_targets, make_plan, start_pose
from servonet.data.offset import offset_labels
from servonet.data.resume import collection_config
from servonet.errors import ConfigError
from servonet.kinematics import euler_xyz_to_matrix, fold_yaw_deg, yaw_deg, yawed_pose
from servonet.workspace import WorkspaceConfig, check_targets, line_samples, table_floor

_BASE = euler_xyz_to_matrix([0.0, 90.0, 0.0])


def _grid(*overrides: str) -> GridConfig:
    cfg = compose_app("collect", ["grid=coarse", *overrides])
    return cast(GridConfig, OmegaConf.to_object(cfg.grid))


def _yaw_of(pose) -> float:
    return yaw_deg(euler_xyz_to_matrix(np.asarray(pose, float)[3:]), _BASE)


# ---------------------------------------------------------------- geometry
def test_yawed_pose_turns_about_the_vertical_only_and_fold_picks_the_nearest_face():
    pose = np.array([255.0, 10.0, 190.0, 0.0, 90.0, 0.0])
    assert np.array_equal(yawed_pose(pose, 0.0), pose)  # no turn: bit for bit
    for yaw in (-44.0, -7.5, 12.0, 30.0, 89.0):
        turned = yawed_pose(pose, yaw)
        assert np.array_equal(turned[:3], pose[:3])
        rot = euler_xyz_to_matrix(turned[3:])
        assert _yaw_of(turned) == pytest.approx(yaw, abs=1e-9)
        assert rot[:, 0] == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)  # the camera still looks straight down
    np.testing.assert_allclose(
        fold_yaw_deg([0.0, 44.9, 45.0, 60.0, 90.0, 134.0, -46.0]), [0, 44.9, -45, -30, 0, 44, 44]
    )


def test_the_approach_line_turns_as_the_movelin_does():
    a = start_pose(_grid(), -20.0)
    b = yawed_pose(np.array([240.0, 30.0, 17.0, 0.0, 90.0, 0.0]), 25.0)
    samples = line_samples(a, b, 5.0)
    yaws = np.array([_yaw_of(p) for p in samples])
    s = np.linalg.norm(samples[:, :3] - a[:3], axis=1) / np.linalg.norm(b[:3] - a[:3])
    np.testing.assert_allclose(yaws, -20.0 + 45.0 * s, atol=1e-6)  # yaw linear in the path parameter
    down = np.array([euler_xyz_to_matrix(p[3:])[:, 0] for p in samples])
    assert np.abs(down - [0.0, 0.0, -1.0]).max() < 1e-9  # every sample looks straight down
    assert np.array_equal(samples[0], a) and np.array_equal(samples[-1], b)


# ---------------------------------------------------------------- the plan
def test_without_rotation_the_plan_and_fingerprint_are_those_of_before():
    g = _grid()
    assert g.yaw_range_deg == 0.0
    plan = make_plan(g, seed=3, die_yaw_deg=0.0, die_yaw_jitter_deg=5.0, blank_fraction=0.1)
    assert all(t.start_yaw_deg == t.arrival_yaw_deg == 0.0 for t in plan)
    np.testing.assert_array_equal(arrival_pose(g, 1, 2, 0.0), [250.0, -40.0, 17.0, 0.0, 90.0, 0.0])
    # the same draws as the plan of a scan without the key: the yaw stream is its own generator
    turned = make_plan(_grid("grid.yaw_range_deg=30"), 3, 0.0, 5.0, 0.1, drawn_die_yaw=lambda s: 10.0)
    assert [(t.die_yaw_deg, t.world_seed, t.blank) for t in turned] == [
        (t.die_yaw_deg, t.world_seed, t.blank) for t in plan
    ]
    cfg = compose_app("collect", ["grid=coarse", "out=/tmp/x"])
    assert "yaw_range_deg" not in collection_config(cfg)["grid"]  # folders from before the key keep their fingerprint
    on = compose_app("collect", ["grid=coarse", "grid.yaw_range_deg=30", "out=/tmp/x"])
    assert collection_config(on)["grid"]["yaw_range_deg"] == 30.0
    with pytest.raises(ConfigError, match="yaw_range_deg"):
        _grid("grid.yaw_range_deg=50")  # beyond 45 the remaining turn is ambiguous under the die's symmetry


def _turned_plan(yaw_range_deg: float) -> tuple:
    """(collect config, its grid, its plan) of the coarse grid turning within ``yaw_range_deg``, die yaw varied."""
    cfg = compose_app(
        "collect",
        [
            "grid=coarse",
            f"grid.yaw_range_deg={yaw_range_deg}",
            "world.randomize.die.enabled=true",
            "blank_fraction=0.2",
        ],
    )
    g = cast(GridConfig, OmegaConf.to_object(cfg.grid))
    return cfg, g, plan_of(cfg, g)


def test_plan_with_rotation_arrives_parallel_to_the_die_as_the_world_lays_it():
    cfg, _, plan = _turned_plan(40)
    from servonet.sim.variation import draw_variation
    from servonet.sim.world_config import WorldConfig

    world = cast(WorldConfig, OmegaConf.to_object(cfg.world))
    turns = []
    for t in plan:
        if t.blank:
            assert t.start_yaw_deg == t.arrival_yaw_deg == 0.0  # blanks do not turn
            continue
        die = draw_variation(world.randomize, t.world_seed, world.die.size_mm).die
        assert die is not None
        lying = t.die_yaw_deg + die.yaw_deg  # the world adds its draw to the placement's yaw
        assert -45.0 <= t.arrival_yaw_deg < 45.0
        assert fold_yaw_deg(lying - t.arrival_yaw_deg) == pytest.approx(0.0, abs=1e-9)
        turns.append(t.arrival_yaw_deg - t.start_yaw_deg)
    turns_a = np.array(turns)
    # uniform in +-40, narrowed where the start would pass +-45
    assert np.abs(turns_a).max() <= 40.0 and turns_a.std() > 12.0
    assert all(abs(t.start_yaw_deg) <= 45.0 for t in plan)
    arrivals = np.array([t.arrival_yaw_deg for t in plan if not t.blank])
    assert arrivals.min() < -30.0 and arrivals.max() > 30.0  # the die factor's 0-90 deg, folded


@pytest.mark.slow  # the workspace check of 62 turned trajectories (~4 s)
def test_every_turned_pose_of_a_plan_passes_the_workspace_checks():
    cfg, g, plan = _turned_plan(45)
    # every turned pose of the plan passes the workspace checks (the real J5 and J6 ranges) before motion
    ws = cast(WorkspaceConfig, OmegaConf.to_object(cfg.workspace))
    targets = grid_targets(g, table_floor(ws), plan)
    assert len(targets) == 3 * len({(t.cell_row, t.cell_col, t.start_yaw_deg, t.arrival_yaw_deg) for t in plan})
    yaws = sorted({round(_yaw_of(t.pose), 6) for t in targets if "hover" in t.label})
    assert len(yaws) > 40
    check_targets(targets, ws)


# ---------------------------------------------------------------- a turning scan
@pytest.mark.slow  # a real (2-cell) collection
def test_rotation_labels_agree_with_the_commanded_yaw_rate(tmp_path):
    out = collect_tiny(
        tmp_path / "yaw",
        [
            "grid=refine",
            "grid.rows=1",
            "grid.cols=2",
            "grid.speed_mm_s=10",
            "grid.yaw_range_deg=30",
            "world.randomize.die.enabled=true",
            "progress=false",
            "fsync=false",
        ],
    )
    from servonet.data.check import load_dataset

    meta, table = load_dataset(out)
    grid = OmegaConf.create(meta["grid"])
    twist = np.stack([table.floats[c] for c in TWIST_COLUMNS], axis=1)
    pose = np.stack([table.floats[c] for c in POSE_COLUMNS], axis=1)
    yaw = np.array([_yaw_of(p) for p in pose])
    offsets = offset_labels(meta, table, out)
    checked = 0
    for traj in meta["trajectories"]:
        idx = np.flatnonzero(table.ints["trajectory"] == traj["trajectory"])
        turn = traj["arrival_yaw_deg"] - traj["start_yaw_deg"]
        assert abs(turn) > 2.0, turn
        start = start_pose(grid, traj["start_yaw_deg"])
        arrival = arrival_pose(grid, traj["cell_row"], traj["cell_col"], traj["arrival_yaw_deg"])
        length_mm = float(np.linalg.norm(arrival[:3] - start[:3]))
        speed = np.linalg.norm(twist[idx, :3], axis=1)
        cruise = speed > 0.98 * grid.speed_mm_s  # the trapezoid's plateau
        assert cruise.sum() >= 20
        # the MoveLin turns about base z only, at the line's rate: turn * v / length
        expected = turn * grid.speed_mm_s / length_mm
        np.testing.assert_allclose(twist[idx][cruise, 5], expected, rtol=0.01)
        assert np.abs(twist[idx][cruise, 3:5]).max() < 0.01 * abs(expected)
        # finite differences of the recorded TCP yaw agree with GetRtCartVel's wz (central, on the rig's clock)
        t = table.floats["t_s"][idx]
        fd = (yaw[idx][2:] - yaw[idx][:-2]) / (t[2:] - t[:-2])
        inner = cruise[1:-1] & cruise[2:] & cruise[:-2]
        np.testing.assert_allclose(fd[inner], twist[idx][1:-1][inner, 5], rtol=0.02)
        # direction labels: the unit turn about +-z; offset labels: the yaw left to arrival
        np.testing.assert_allclose(
            table.labels[idx][cruise, 3:], [[0.0, 0.0, np.sign(turn)]] * int(cruise.sum()), atol=1e-6
        )
        np.testing.assert_allclose(offsets[idx, 5], traj["arrival_yaw_deg"] - yaw[idx], atol=0.02)
        assert np.abs(offsets[idx, 3:5]).max() < 0.02
        assert abs(offsets[idx[0], 5] - turn) < 0.1 * abs(turn) + 0.5 and abs(offsets[idx[-1], 5]) < 0.5
        assert abs(yaw[idx[-1]] - traj["arrival_yaw_deg"]) < 0.5  # it arrives turned
        checked += int(inner.sum())
    assert checked > 40


def test_training_records_rotation_and_refuses_a_mix():
    from servonet.data import VelocityDataModule
    from servonet.errors import DatasetError

    dm = VelocityDataModule(paths=["turned", "plain"])
    turned, plain = {"grid": {"yaw_range_deg": 30.0}, "path": "turned"}, {"grid": {}, "path": "plain"}
    assert dm._yaw([turned, {**turned, "path": "plain"}]) is True  # the policy's head.yaw at export
    assert dm._yaw([plain]) is False  # folders from before rotation: no yaw
    with pytest.raises(DatasetError, match=r"only \['turned'\] were collected with rotation"):
        dm._yaw([turned, plain])
    turning = VelocityDataModule(paths=["turned"], augment={"enabled": True, "rotate_deg": 45.0})
    with pytest.raises(DatasetError, match=r"collected with rotation, and data.augment.rotate_deg=45 .*rotate_deg=0"):
        turning._yaw([turned])
    assert turning._yaw([plain]) is False  # plain data: the turn augments it
