"""The mount correction's model, file and image shift, and the reference view's parsing (no rig)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from servonet.errors import ConfigError, PolicyError
from servonet.vision.config import DieDetectConfig
from servonet.vision.die import detect_die
from servonet.vision.mount import MountCorrection, depth_offset_mm, fit_mount_correction
from servonet.vision.reference import ReferenceView

HEIGHTS = np.array([17.0, 25.0, 33.0])


def test_fit_separates_the_constant_and_the_inverse_depth_terms():
    depth = HEIGHTS + 10.0
    shift = np.column_stack([3.0 + 240.0 / depth, -1.5 - 80.0 / depth])  # reference - measured
    measured = np.array([[320.0, 240.0]] * 3)
    c = fit_mount_correction(HEIGHTS, measured, measured + shift, 10.0, (480, 640))
    assert c.a_px == pytest.approx((3.0, -1.5), abs=1e-9)
    assert c.b_px_mm == pytest.approx((240.0, -80.0), abs=1e-7)
    assert c.residual_px < 1e-9
    assert c.shift_px(50.0) == pytest.approx([3.0 + 240.0 / 60.0, -1.5 - 80.0 / 60.0])


def test_depth_offset_from_areas_of_a_shrinking_blob():
    side_px = 6000.0 / (HEIGHTS + 12.5)  # linear size ~ 1 / depth
    assert depth_offset_mm(HEIGHTS, side_px**2) == pytest.approx(12.5, abs=1e-9)
    with pytest.raises(PolicyError, match="did not shrink"):
        depth_offset_mm(HEIGHTS, (side_px**2)[::-1])


def _blob(u: float, v: float) -> np.ndarray:
    """A smooth bright blob centred at (u, v) px, (480, 640, 3) uint8."""
    yy, xx = np.mgrid[0:480, 0:640]
    grey = 250.0 * np.exp(-((xx - u) ** 2 + (yy - v) ** 2) / (2 * 15.0**2))
    return np.repeat(grey.round().astype(np.uint8)[..., None], 3, axis=2)


def _weighted_centroid(img: np.ndarray) -> np.ndarray:
    g = img[..., 0].astype(float)
    yy, xx = np.mgrid[0 : g.shape[0], 0 : g.shape[1]]
    return np.array([(g * xx).sum(), (g * yy).sum()]) / g.sum()


def test_apply_moves_the_image_by_the_sub_pixel_shift_at_that_height():
    c = MountCorrection((2.25, -3.5), (90.0, 30.0), 10.0, tuple(HEIGHTS), 0.0, (480, 640))
    img = _blob(300.3, 200.6)
    before = _weighted_centroid(img)
    assert detect_die(img, DieDetectConfig()) is not None
    for z in (17.0, 40.0):
        moved = _weighted_centroid(c.apply(img, z)) - before
        assert moved == pytest.approx(c.shift_px(z), abs=0.05)  # uint8 rounding of the bilinear blend
    # the edges are replicated, not black
    shifted = c.apply(np.full((480, 640, 3), 90, np.uint8), 17.0)
    assert shifted.min() == 90


def test_file_round_trip_and_clear_errors(tmp_path):
    c = MountCorrection((2.0, -1.0), (90.0, 30.0), 10.5, (17.0, 25.0), 0.3, (480, 640))
    path = tmp_path / "cal" / "mount.json"
    c.save(path)
    assert MountCorrection.load(path) == c
    assert json.loads(path.read_text())["depth_offset_mm"] == 10.5
    with pytest.raises(ConfigError, match=r"no such file.*servonet-calibrate"):
        MountCorrection.load(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(ConfigError, match="not a servonet-calibrate file"):
        MountCorrection.load(tmp_path / "bad.json")
    with pytest.raises(ConfigError, match="640x480 frames, the camera gives 320x240"):
        c.check_camera((240, 320), "control.mount_correction=x")


def test_reference_view_round_trip_and_a_policy_without_one_is_refused(tmp_path):
    from servonet.deploy.policy import Policy

    view = ReferenceView(
        (17.0, 25.0), (319.5, 319.6), (239.4, 239.5), (1e5, 7e4), (50, 40), (1.0, 0.5), (480, 640), DieDetectConfig()
    )
    assert ReferenceView.from_dict(json.loads(json.dumps(view.as_dict())), "x") == view
    with pytest.raises(PolicyError, match="reference_view is malformed"):
        ReferenceView.from_dict({"heights_mm": [17.0]}, "x")
    meta = {"role": "refine", "input_hw": [48, 64], "input_name": "images", "scale": 1 / 255}
    old = Policy(tmp_path, meta, session=None)
    with pytest.raises(PolicyError, match=r"has no reference_view in policy\.json.*re-export"):
        old.reference_view()
    assert Policy(tmp_path, {**meta, "reference_view": view.as_dict()}, session=None).reference_view() == view
