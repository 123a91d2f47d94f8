"""Distractors pasted onto training frames (issue 11's clutter): the geometry, the die kept clear.

Oracles: the simulator's own render (where the die's white pixels really are), the
pinhole formula for a disc seen straight down, and a fault injection (the keep-out
check switched off) that the die-untouched check must catch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from servonet.data import distractors as distractors_module
from servonet.data.augment import augment_image
from servonet.data.check import LabelTable
from servonet.data.config import AugmentConfig
from servonet.data.distractor_config import DistractorConfig
from servonet.data.distractors import die_mask, paste_distractors
from servonet.data.format import POSE_COLUMNS
from servonet.data.frame_view import camera_axes_in_tool, frame_views, project_points
from servonet.errors import ConfigError, DatasetError
from servonet.kinematics import inverse_kinematics
from servonet.sim import SimWorld, WorldConfig
from servonet.sim.model import endoscope_intrinsics
from servonet.sim.parts import endoscope_orientation

DIE = (255.0, 0.0)


def _meta(world: WorldConfig | None = None, die=DIE, blank=False) -> dict:
    w = world or WorldConfig()
    return {
        "camera": {"intrinsics": endoscope_intrinsics(w)},
        "config": {"world": {"endoscope": {"offset_tool_mm": list(w.endoscope.offset_tool_mm),
                                           "tilt_deg": w.endoscope.tilt_deg},
                             "die": {"size_mm": w.die.size_mm}}},
        "trajectories": [{"trajectory": 0, "die_x_mm": die[0], "die_y_mm": die[1], "blank": blank}],
    }  # fmt: skip


def _table(poses) -> LabelTable:
    poses = np.asarray(poses, float).reshape(-1, 6)
    n = len(poses)
    return LabelTable(
        names=[f"frame_{i:06d}.png" for i in range(n)],
        lines=np.arange(n) + 2,
        labels=np.zeros((n, 6), np.float32),
        ints={"trajectory": np.zeros(n, np.int64)},
        floats={c: poses[:, i] for i, c in enumerate(POSE_COLUMNS)},
    )


def _views(poses, **kw):
    return frame_views(_meta(**kw), _table(poses), "mem")


def _touched_by_die(views, k, hw) -> np.ndarray:
    """(H, W) bool: every network pixel the die's hull reaches (drawn at 4x, no margin)."""
    fine = die_mask(views, k, hw, 0.0, ss=4) > 0
    return np.asarray(fine.reshape(hw[0], 4, hw[1], 4).any(axis=(1, 3)))


def test_camera_axes_are_the_sim_endoscope():
    for tilt in (0.0, 2.5, -7.0):
        cfg = WorldConfig()
        cfg.endoscope.tilt_deg = tilt
        np.testing.assert_allclose(camera_axes_in_tool(tilt), endoscope_orientation(cfg), atol=1e-12)


@pytest.fixture(scope="module")
def world():
    w = SimWorld(WorldConfig())
    yield w
    w.close()


@pytest.mark.parametrize(
    "pose",
    [
        [255.0, 0.0, 190.0, 0.0, 90.0, 0.0],  # the base pose, die at the view's centre
        [240.0, 40.0, 150.0, 0.0, 90.0, 0.0],  # off to one side, on the way down
        [262.0, -6.0, 40.0, 0.0, 90.0, 0.0],  # the refine start, die 7-9 mm off
        [255.0, 2.0, 25.0, 0.0, 90.0, 0.0],  # close to arrival
    ],
)
def test_die_rendered_by_the_sim_lies_inside_its_projected_hull(world, pose):
    world.set_joints(inverse_kinematics(pose, np.zeros(6)))
    world.place_die(*DIE, 0.0)
    image = world.render_endoscope()
    die_px = image.min(axis=2) > 200  # the white die (the nominal table is dark)
    assert die_px.sum() > 200
    views = _views([pose])
    inside = die_mask(views, 0, image.shape[:2], 1.0) > 0
    assert not np.any(die_px & ~inside), f"{int((die_px & ~inside).sum())} die pixels outside the hull"
    assert inside.sum() < 3.0 * die_px.sum()  # tight: a hull over half the frame would pass the line above
    uv, _ = project_points([*DIE, 16.0], views.cam_rot[0], views.cam_pos_mm[0], tuple(views.intrinsics[0]))
    rows, cols = np.nonzero(die_px)
    top_px = 16.0 * views.intrinsics[0, 0] / (views.cam_pos_mm[0, 2] - 16.0)  # the top face's edge in px
    assert math.hypot(cols.mean() - uv[0], rows.mean() - uv[1]) < 0.25 * top_px


def _random_views(rng, n):
    """Frames from anywhere over the die a collection reaches (z 25-200 mm, up to 80 mm off)."""
    poses = [[DIE[0] + rng.uniform(-60, 60), DIE[1] + rng.uniform(-80, 80), rng.uniform(25, 200), 0, 90, 0]
             for _ in range(n)]  # fmt: skip
    return _views(poses)


@pytest.mark.parametrize("clearance_mm", [4.0, 0.0])
def test_pasted_objects_never_touch_the_die(clearance_mm):
    rng = np.random.default_rng(11)
    hw = (48, 64)
    views = _random_views(rng, 150)
    cfg = DistractorConfig(enabled=True, probability=1.0, count=[2, 2], distance_mm=[0.0, 40.0],
                           clearance_mm=clearance_mm, height_mm=[2.0, 12.0])  # fmt: skip
    pasted, changed = 0, 0
    for k in range(len(views)):
        image = np.full((*hw, 3), 0.3, np.float32)
        out, n = paste_distractors(image, views, k, cfg, np.random.default_rng(k))
        diff = np.abs(out - image).max(axis=2) > 0
        assert not np.any(diff & _touched_by_die(views, k, hw)), f"frame {k}: a distractor covers the die"
        pasted += n > 0
        changed += bool(diff.any())
    # objects are placed on (nearly) every frame, and seen on most (from low down, 40 mm off is out of view)
    assert pasted >= 0.9 * len(views) and 0.7 * len(views) <= changed <= pasted


def test_the_die_check_catches_a_paste_without_keep_out(monkeypatch):
    """Fault injection: with the keep-out mask emptied, the check above sees the die covered."""
    monkeypatch.setattr(distractors_module, "die_mask", lambda views, k, hw, margin, ss=1: np.zeros(
        (hw[0] * ss, hw[1] * ss), np.uint8))  # fmt: skip
    rng = np.random.default_rng(11)
    hw = (48, 64)
    views = _random_views(rng, 150)
    cfg = DistractorConfig(enabled=True, probability=1.0, count=[2, 2], distance_mm=[0.0, 40.0], clearance_mm=0.0)
    covered = 0
    for k in range(len(views)):
        image = np.full((*hw, 3), 0.3, np.float32)
        out, _ = paste_distractors(image, views, k, cfg, np.random.default_rng(k))
        covered += bool(np.any((np.abs(out - image).max(axis=2) > 0) & _touched_by_die(views, k, hw)))
    assert covered >= 10


@pytest.mark.parametrize("cam_height_mm", [90.0, 150.0, 240.0])
def test_object_size_and_place_follow_the_camera_height(cam_height_mm):
    """A cylinder of radius r at d from the die, seen straight down: a disc of f r / depth px, f d / depth off."""
    tcp_z = cam_height_mm - 26.0  # the lens sits 26 mm above the TCP
    views = _views([[*DIE, tcp_z, 0.0, 90.0, 0.0]])
    r, d = cam_height_mm / 15.0, cam_height_mm * 0.28 + 2.0  # in view at every height
    cfg = DistractorConfig(enabled=True, probability=1.0, count=[1, 1], distance_mm=[d, d], clearance_mm=0.0,
                           radius_mm=[r, r], height_mm=[1.0, 1.0], shapes=["cylinder"],
                           colours=[[1.0, 0.0, 0.0]], shade=[1.0, 1.0], side_shade=[0.5, 0.5])  # fmt: skip
    image = np.zeros((480, 640, 3), np.float32)
    out, n = paste_distractors(image, views, 0, cfg, np.random.default_rng(0))
    assert n == 1
    f = float(views.intrinsics[0, 0])
    depth = cam_height_mm - 1.0  # to the cylinder's top face
    weight = out[..., 0] - out[..., 1]  # red coverage (the side is half as bright)
    area = float(out[..., 0].sum())
    top = (out[..., 0] > 0.99) & (out[..., 1] < 0.01)
    expected = math.pi * (f * r / depth) ** 2
    assert area == pytest.approx(expected, rel=0.06)  # the top face plus a sliver of side at half weight
    assert top.sum() == pytest.approx(expected, rel=0.06)
    rows, cols = np.nonzero(weight > 0)
    w = weight[rows, cols]
    centre = np.array([np.average(cols, weights=w), np.average(rows, weights=w)])
    die_uv, _ = project_points([*DIE, 0.0], views.cam_rot[0], views.cam_pos_mm[0], tuple(views.intrinsics[0]))
    assert float(np.hypot(*(centre - die_uv))) == pytest.approx(f * d / depth, rel=0.03)
    assert np.allclose(out[top], [1.0, 0.0, 0.0])  # the palette colour at the drawn shade


def test_blank_frames_seed_and_probability():
    hw = (48, 64)
    views = _views([[*DIE, 100.0, 0.0, 90.0, 0.0]], blank=True)
    cfg = DistractorConfig(enabled=True, probability=1.0, count=[2, 2], distance_mm=[0.0, 0.0], clearance_mm=0.0)
    image = np.full((*hw, 3), 0.3, np.float32)
    out, n = paste_distractors(image, views, 0, cfg, np.random.default_rng(5))
    assert n == 2  # no die: the nearest placement is allowed
    again, _ = paste_distractors(image, views, 0, cfg, np.random.default_rng(5))
    assert np.array_equal(out, again)
    none = DistractorConfig(enabled=True, probability=0.0)
    assert np.array_equal(paste_distractors(image, views, 0, none, np.random.default_rng(5))[0], image)


def test_augment_image_pastes_before_the_photometric_steps():
    views = _views([[*DIE, 100.0, 0.0, 90.0, 0.0]])
    flat = torch.full((3, 48, 64), 0.3)
    off = {"brightness": 0.0, "contrast": 0.0, "shift_px": 0, "noise_std": 0.0}
    cfg = AugmentConfig(distractors=DistractorConfig(enabled=True, probability=1.0, colours=[[0.9, 0.78, 0.12]]),
                        **off)  # fmt: skip
    out = augment_image(flat, cfg, torch.Generator().manual_seed(1), views=views, row=0)
    assert float((out - flat).abs().amax()) > 0.2
    with pytest.raises(ValueError, match="views"):
        augment_image(flat, cfg, torch.Generator().manual_seed(1))
    assert torch.equal(augment_image(flat, AugmentConfig(**off), torch.Generator().manual_seed(1)), flat)


def test_config_and_meta_are_checked():
    with pytest.raises(ConfigError, match="keep_out_px"):
        DistractorConfig(keep_out_px=0.5)
    with pytest.raises(ConfigError, match=r"colours\[1\]"):
        DistractorConfig(colours=[[0.1, 0.2, 0.3], [1.2, 0.0, 0.0]])
    with pytest.raises(ConfigError, match="shapes"):
        DistractorConfig(shapes=["sphere"])
    with pytest.raises(ConfigError, match="count"):
        DistractorConfig(count=[2, 1])
    meta = _meta()
    del meta["camera"]
    with pytest.raises(DatasetError, match="intrinsics"):
        frame_views(meta, _table([[*DIE, 100.0, 0.0, 90.0, 0.0]]), "here")
    meta = _meta()
    meta["trajectories"] = []
    with pytest.raises(DatasetError, match=r"trajectories \[0\]"):
        frame_views(meta, _table([[*DIE, 100.0, 0.0, 90.0, 0.0]]), "here")


def test_datamodule_pastes_onto_train_frames_only(tiny_coarse_dataset, tmp_path):
    from servonet.data import VelocityDataModule

    hw = (48, 64)
    photometric_off = {"enabled": True, "brightness": 0.0, "contrast": 0.0, "shift_px": 0, "noise_std": 0.0}
    kw = dict(paths=[str(tiny_coarse_dataset)], image_hw=list(hw), cache_dir=str(tmp_path / "cache"))
    plain = VelocityDataModule(**kw, augment=photometric_off)
    aug = VelocityDataModule(
        **kw, augment={**photometric_off, "distractors": {"enabled": True, "probability": 1.0, "count": [2, 2]}}
    )
    plain.setup("fit")
    aug.setup("fit")
    assert plain.train_set is not None and aug.train_set is not None and aug.train_set.views is not None
    assert len(aug.train_set.views) == len(aug.labels)
    differ = 0
    for i in range(0, len(aug.train_set), max(1, len(aug.train_set) // 30)):
        xa, ya = aug.train_set[i]
        xp, yp = plain.train_set[i]
        assert torch.equal(ya, yp)
        changed = (xa - xp).abs().amax(dim=0).numpy() > 0
        row = int(aug.train_indices[i])
        if not aug.train_set.views.blank[row]:
            assert not np.any(changed & _touched_by_die(aug.train_set.views, row, hw)), f"train item {i}"
        differ += bool(changed.any())
    assert differ >= 20
    assert aug.val_set is not None and plain.val_set is not None
    assert torch.equal(aug.val_set[0][0], plain.val_set[0][0])
