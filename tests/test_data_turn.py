"""The sample turned as by a tool yaw (data.augment.rotate_deg, issue 12): view and label, against the sim."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import pytest
import torch

from servonet.control.image_yaw import to_base_frame
from servonet.data.augment import augment_image, augment_sample, turn_label
from servonet.data.config import AugmentConfig
from servonet.errors import ConfigError
from servonet.kinematics import inverse_kinematics, yawed_pose

SEED_Q = np.array([0.0, -7.93, 36.36, 0.0, -28.43, 0.0])
ONLY_TURN: dict[str, Any] = {"brightness": 0.0, "contrast": 0.0, "shift_px": 0, "noise_std": 0.0}


def _small(image: np.ndarray) -> torch.Tensor:
    small = cv2.resize(image, (64, 48), interpolation=cv2.INTER_AREA)
    return torch.from_numpy(small.astype(np.float32).transpose(2, 0, 1) / 255.0)


def test_the_turned_view_is_the_view_of_a_turned_tool():
    """Oracle: the sim's render with the tool turned about base z (the endoscope on the tool's axis)."""
    from servonet.sim import SimWorld, WorldConfig

    world = SimWorld(WorldConfig())
    try:
        world.place_die(262.0, 8.0, 10.0)
        views = {}
        for yaw in (0.0, 20.0, -35.0):
            world.set_joints(inverse_kinematics(yawed_pose(np.r_[255.0, 0.0, 90.0, 0.0, 90.0, 0.0], yaw), SEED_Q))
            views[yaw] = _small(world.render_endoscope())
    finally:
        world.close()
    centre = (slice(None), slice(8, 40), slice(12, 52))  # the corners the turn brings in are replicated edges

    def grey_levels(a: torch.Tensor, b: torch.Tensor) -> float:  # mean absolute difference, 0-255
        return float((a - b)[centre].abs().mean()) * 255

    def turned(by: float) -> torch.Tensor:
        return augment_image(views[0.0], AugmentConfig(**ONLY_TURN), torch.Generator().manual_seed(0), turn_deg=by)

    for yaw in (20.0, -35.0):  # measured: 2.3 and 4.2 grey levels against 14-20 unturned
        unturned = grey_levels(views[0.0], views[yaw])
        assert grey_levels(turned(yaw), views[yaw]) < min(5.0, 0.35 * unturned)
        assert grey_levels(turned(-yaw), views[yaw]) > 0.7 * unturned  # the other way: no nearer


def test_the_label_turns_so_the_loop_turns_it_back():
    label = np.array([1.0, 0.0, -0.5, 0.0, 0.0, 0.3], np.float32)
    assert turn_label(label, 90.0) == pytest.approx([0.0, -1.0, -0.5, 0.0, 0.0, 0.3], abs=1e-6)
    rng = np.random.default_rng(3)
    for _ in range(20):
        d, psi = rng.normal(size=6).astype(np.float32), float(rng.uniform(-45, 45))
        back = to_base_frame(turn_label(d, psi)[:3], psi)  # what the loop does with the network's answer
        assert back == pytest.approx(d[:3], abs=1e-5)


def test_a_sample_turns_within_its_range_and_not_at_all_without_it():
    image = torch.rand(3, 48, 64, generator=torch.Generator().manual_seed(5))
    label = np.array([0.6, 0.0, -0.8, 0.0, 0.0, 0.0], np.float32)
    plain_cfg = AugmentConfig()  # rotate_deg 0: the samples of before, bit for bit (no draw)
    out, same = augment_sample(image, label, plain_cfg, torch.Generator().manual_seed(1))
    assert same is label and torch.equal(out, augment_image(image, plain_cfg, torch.Generator().manual_seed(1)))
    cfg = AugmentConfig(rotate_deg=30.0, **ONLY_TURN)
    turns = []
    for seed in range(40):
        _, turned = augment_sample(image, label, cfg, torch.Generator().manual_seed(seed))
        assert np.linalg.norm(turned) == pytest.approx(1.0, abs=1e-6) and turned[2] == pytest.approx(-0.8)
        turns.append(-np.degrees(np.arctan2(turned[1], turned[0])))
    assert max(np.abs(turns)) <= 30.0 and np.ptp(turns) > 40.0  # spread over the range
    with pytest.raises(ConfigError, match="rotate_deg"):
        AugmentConfig(rotate_deg=-1.0)
