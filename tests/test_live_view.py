"""Following a servo run: the overlay geometry, and a Rerun recording of a sim run read back with rerun's own reader."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from servonet.apps.overlay import draw_overlay, image_velocity

DOWN = {"tcp_alpha_deg": 0.0, "tcp_beta_deg": 90.0, "tcp_gamma_deg": 0.0}  # camera looking down the base -z


def test_predicted_velocity_maps_to_the_image_axes_of_the_mount():
    # At [0, 90, 0] the tool's x is base -z (the view axis), y is base y (image right), z is base x (image down).
    (d, axial) = image_velocity({**DOWN, "pred_v1": 1.0, "pred_v2": 0.0, "pred_v3": 0.0})
    np.testing.assert_allclose(d, [0.0, 1.0], atol=1e-12)
    assert axial == pytest.approx(0.0, abs=1e-12)
    (d, _) = image_velocity({**DOWN, "pred_v1": 0.0, "pred_v2": -2.0, "pred_v3": 0.0})
    np.testing.assert_allclose(d, [-1.0, 0.0], atol=1e-12)  # normalized: a unit direction
    (d, axial) = image_velocity({**DOWN, "pred_v1": 0.0, "pred_v2": 0.0, "pred_v3": -1.0})
    np.testing.assert_allclose(d, [0.0, 0.0], atol=1e-12)
    assert axial == pytest.approx(1.0)  # descending = along the view
    assert image_velocity({**DOWN, "pred_v1": np.nan, "pred_v2": 0.0, "pred_v3": 0.0}) is None


def _text_pixels(image: np.ndarray) -> int:
    """Near-white pixels in the top-left band where the overlay writes its state lines."""
    return int((image[5:100, 5:330].min(axis=2) > 225).sum())


def _green(image: np.ndarray) -> np.ndarray:
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return (g > 170) & (r < 110) & (b < 130)


def test_overlay_draws_the_arrow_where_the_velocity_points():
    image = np.full((480, 640, 3), 90, np.uint8)
    out = draw_overlay(image, {**DOWN, "pred_v1": 0.0, "pred_v2": 1.0, "pred_v3": 0.0, "branch": "cnn"})
    ys, xs = np.nonzero(_green(out))
    assert len(xs) > 100 and xs.max() > 320 + 150 and xs.min() >= 320 - 5  # from the centre to the right
    assert abs(np.median(ys) - 240) < 6
    assert _text_pixels(out) > 300 and _text_pixels(image) == 0
    assert np.array_equal(image, np.full((480, 640, 3), 90, np.uint8))  # the input frame is not drawn on


@pytest.mark.slow
def test_a_sim_servo_run_is_saved_as_a_rerun_recording_with_the_overlay(tiny_policies, tmp_path):
    pytest.importorskip("rerun", reason="rerun-sdk is the viewer extra (scripts/test.sh installs it)")
    import imageio.v3 as iio
    from rerun.chunk import RrdReader

    from conftest import compose_app
    from servonet.apps.servo import servo
    from servonet.kinematics import MECA500

    out = tmp_path / "run"
    cfg = compose_app(
        "servo",
        [
            f"policy.coarse={tiny_policies.coarse}",
            f"policy.refine={tiny_policies.refine}",
            "start=[250,-5,150,0,90,0]",
            "die=[248,-3,0]",
            f"out={out}",
            "viewer=rrd",
            "record.scene_video=false",
            "record.plots=false",
            "record.mlflow=false",
        ],
    )
    servo(cfg)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rerun_recording"] == str(out / "servo.rrd")
    steps = pd.read_csv(out / "steps.csv")
    chunks = RrdReader(out / "servo.rrd").store().stream().to_chunks()
    by_entity: dict[str, list] = {}
    for chunk in chunks:
        by_entity.setdefault(str(chunk.entity_path), []).append(chunk.to_record_batch().to_pandas())
    tables = {k: pd.concat(v, ignore_index=True) for k, v in by_entity.items()}
    for entity in ("endoscope/image", "world/tcp_path", "status/branch", "safety/status", "joints/speed_ratio/J3"):
        assert f"/{entity}" in tables, sorted(tables)
    j3 = tables["/joints/speed_ratio/J3"].sort_values("step")
    assert list(j3["step"]) == list(steps["step"])  # one point per tick on the step timeline
    want = steps["qdot_cmd3"].abs() / MECA500.joint_speed_limits_deg_s[2]
    np.testing.assert_allclose([v[0] for v in j3["Scalars:scalars"]], want, rtol=1e-9)
    path = tables["/world/tcp_path"].sort_values("step").iloc[-1]["LineStrips3D:strips"][0]
    assert len(path) == len(steps)
    np.testing.assert_allclose(np.stack(path)[-1], steps[["tcp_x_mm", "tcp_y_mm", "tcp_z_mm"]].iloc[-1], atol=1e-3)
    branches = [t[0] if isinstance(t, list | np.ndarray) else t for t in tables["/status/branch"]["TextLog:text"]]
    assert branches[0].startswith("cnn/coarse")
    images = tables["/endoscope/image"]
    assert len(images) == len(steps)
    blob = images.iloc[len(images) // 2]["EncodedImage:blob"][0]
    frame = iio.imread(bytes(np.asarray(blob, dtype=np.uint8)), extension=".jpg")
    assert frame.shape == (480, 640, 3) and _text_pixels(frame) > 300  # the overlay's state lines
    video = iio.imread(out / "endoscope.mp4", index=len(steps) // 2)
    assert _text_pixels(video) > 300  # the saved video carries the same overlay
