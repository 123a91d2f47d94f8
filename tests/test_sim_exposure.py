"""Exposure blur of the simulated endoscope (issue 12): speed costs sharpness, rest costs nothing."""

from __future__ import annotations

import numpy as np
import pytest

from servonet.errors import ConfigError
from servonet.rig import open_rig
from servonet.sim.config import SimCameraConfig

EXPOSURE_S, SAMPLES, SPEED_MM_S, Z_MM = 1 / 30, 16, 60.0, 60.0


def _rig(exposure_s: float):
    camera = {"kind": "sim", "exposure_s": exposure_s, "exposure_samples": SAMPLES}
    return open_rig({"robot": {"kind": "sim"}, "camera": camera, "world": {}, "force_sensor": {"kind": "none"}})


def _still(rig, pose) -> np.ndarray:
    rig.robot.move_pose(pose)
    rig.robot.wait_idle(30)
    return rig.camera.read().image.astype(float).mean(axis=2)


def _edge_spread_px(profile: np.ndarray, edge: slice, lo: float, hi: float) -> float:
    """Length of a blurred step from its second moment: a box blur of length L has slope variance L²/12.

    Args:
        profile: intensity along the motion axis.
        edge: the pixels holding one edge (and only it).
        lo: the level on the table's side of it.
        hi: the level on the die's side.
    """
    f = (profile[edge] - lo) / (hi - lo)
    slope = np.abs(np.diff(f))
    w = slope / slope.sum()
    x = np.arange(len(w))
    mean = (w * x).sum()
    return float(np.sqrt(12.0 * (w * (x - mean) ** 2).sum()))


@pytest.mark.slow
def test_moving_frame_is_blurred_by_speed_times_exposure_along_the_motion():
    with _rig(EXPOSURE_S) as rig:
        robot, clock = rig.robot, rig.clock
        rig.place_target(255.0, 0.0, 0.0)
        robot.move_pose([255.0, -20.0, Z_MM, 0.0, 90.0, 0.0])
        robot.wait_idle(30)
        robot.set_cart_lin_vel(SPEED_MM_S)
        robot.move_lin([255.0, 20.0, Z_MM, 0.0, 90.0, 0.0])  # along base y, cruising by y = 0
        while robot.pose()[1] < 0.0:
            clock.sleep(0.005)
        assert np.linalg.norm(robot.cart_vel()[:3]) == pytest.approx(SPEED_MM_S, rel=1e-3)
        moving = rig.camera.read().image.astype(float).mean(axis=2)
        end = robot.pose()
        robot.wait_idle(30)
        still_end = _still(rig, end)
        start = end.copy()
        start[1] -= SPEED_MM_S * EXPOSURE_S  # where the exposure began
        still_start = _still(rig, start)
    # the die (white) in the still frame; a band of rows above its pips
    mask = still_end > 200
    rows, cols = np.flatnonzero(mask.sum(1) > 20), np.flatnonzero(mask.sum(0) > 20)
    (r0, r1), (c0, c1) = rows[[0, -1]], cols[[0, -1]]
    band = slice(r0 + (r1 - r0) // 20, r0 + (r1 - r0) // 7)
    profile = {k: im[band].mean(axis=0) for k, im in (("moving", moving), ("end", still_end), ("start", still_start))}
    # prediction: v * exposure * px/mm = how far the die moved in the image during the exposure
    weight = np.clip((profile["end"] - 120.0) / 100.0, 0, 1), np.clip((profile["start"] - 120.0) / 100.0, 0, 1)
    centre = [float((w * np.arange(len(w))).sum() / w.sum()) for w in weight]
    predicted_px = abs(centre[0] - centre[1])
    assert 10.0 < predicted_px < 30.0  # ~8.5 px/mm at z = 60 mm
    mid = (c0 + c1) // 2
    hi = float(np.median(profile["end"][mid - 4 : mid + 5]))  # the die's face
    # the die moved toward -x in the image during the exposure: each edge smears from its still
    # position over the prediction toward +x (windows of that edge only, no table line inside)
    edges = {
        "left": (slice(c0 - 8, c0 + 28), slice(c0 - 20, c0 - 4)),
        "right": (slice(c1 - 8, c1 + 28), slice(c1 + 30, c1 + 40)),
    }
    for edge, table in edges.values():  # both edges across the motion: smeared by the prediction
        lo = float(np.median(profile["end"][table]))
        still_px = _edge_spread_px(profile["end"], edge, lo, hi)
        moving_px = _edge_spread_px(profile["moving"], edge, lo, hi)
        assert still_px < 2.0  # the still frame is sharp
        blur_px = np.sqrt(moving_px**2 - still_px**2)
        print(
            f"edge spread {blur_px:.2f} px (moving {moving_px:.2f}, still {still_px:.2f}), predicted {predicted_px:.2f}"
        )
        assert blur_px == pytest.approx(predicted_px, rel=0.10)
    # along the motion the edges stay sharp: the die's top edge, columns away from its sides
    column = slice(c0 + (c1 - c0) // 3, c1 - (c1 - c0) // 3)
    top = moving[:, column].mean(axis=1)
    assert _edge_spread_px(top, slice(r0 - 20, r0 + 6), float(np.median(top[r0 - 40 : r0 - 10])), hi) < 2.0


@pytest.mark.slow
def test_a_still_frame_is_unchanged_by_the_exposure():
    frames = []
    for exposure_s in (0.0, EXPOSURE_S):
        with _rig(exposure_s) as rig:
            rig.place_target(250.0, 5.0, 10.0)
            frames.append(_still(rig, [252.0, 3.0, 80.0, 0.0, 90.0, 0.0]))
    np.testing.assert_array_equal(frames[0], frames[1])


def test_exposure_settings_are_validated():
    assert SimCameraConfig().exposure_s == 0.0  # off by default: frames as before, one render each
    with pytest.raises(ConfigError, match="exposure_s"):
        SimCameraConfig(exposure_s=0.5)
    with pytest.raises(ConfigError, match="exposure_samples"):
        SimCameraConfig(exposure_s=0.01, exposure_samples=1)
