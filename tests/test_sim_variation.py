"""World variation (issue 11): every factor changes the frame, only where it should, the same way per seed.

Oracles: the nominal render of the same pose (what a factor must leave alone),
a pinhole projection with the drawn tilt (mount), PIL's JPEG at the same quality
(MJPEG), a second rig rendered at the earlier time (latency).
"""

from __future__ import annotations

import dataclasses
import io
import math

import cv2
import numpy as np
import pytest
from PIL import Image

from servonet.errors import ConfigError
from servonet.kinematics import inverse_kinematics
from servonet.sim import SimCamera, SimCameraConfig, SimClock, SimRobot, SimRobotConfig, SimWorld, WorldConfig
from servonet.sim.sensor import SensorEffects, apply_sensor, jpeg_roundtrip
from servonet.sim.variation import Variation, draw_variation
from servonet.sim.variation_config import FACTORS, ClutterVariation, DieVariation, RandomizeConfig

BASE = [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]
DIE = (255.0, 0.0, 0.0)


def _all_on(**overrides) -> WorldConfig:
    cfg = WorldConfig()
    for f in FACTORS:
        getattr(cfg.randomize, f).enabled = True
    for key, value in overrides.items():
        setattr(cfg.randomize, key, value)
    return cfg


@pytest.fixture(scope="module")
def varied():
    """A world built with every factor on (textures, clutter slots), at the base pose over the die."""
    w = SimWorld(_all_on())
    w.set_joints(inverse_kinematics(BASE, np.zeros(6)))
    w.reset_variation()
    w.place_die(*DIE)
    yield w
    w.close()


def _only(world: SimWorld, factor: str, seed: int) -> Variation:
    """The world of ``seed`` with only ``factor`` drawn (the other factors nominal)."""
    full = draw_variation(world.cfg.randomize, seed, world.cfg.die.size_mm)
    return Variation(seed=seed, **{factor: getattr(full, factor)})


def _render(world: SimWorld, variation: Variation) -> np.ndarray:
    world.set_variation(variation)
    return world.render_endoscope()


def _die_pixel(world: SimWorld, xyz_mm) -> np.ndarray:
    """Pinhole projection (u, v) px of a base-frame point with the world's current camera pose."""
    cam = world.model.camera("endoscope").id
    pos, rot = world.data.cam_xpos[cam], world.data.cam_xmat[cam].reshape(3, 3)
    p = rot.T @ (np.asarray(xyz_mm, float) / 1000.0 - pos)
    k = world.intrinsics
    return np.array([k["cx"] + k["fx"] * p[0] / -p[2], k["cy"] - k["fy"] * p[1] / -p[2]])


def _white_centroid(image: np.ndarray) -> np.ndarray:
    mask = (image.min(axis=2) > 180).astype(np.uint8)
    _, _, stats, centroids = cv2.connectedComponentsWithStats(mask)
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return centroids[k]


def _changed(a: np.ndarray, b: np.ndarray, level: int = 3) -> np.ndarray:
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > level


def _distance_map(shape, centre_px) -> np.ndarray:
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    return np.hypot(xx - centre_px[0], yy - centre_px[1])


# ----------------------------------------------------------------- schema and draws
def test_ranges_are_validated_naming_the_key():
    with pytest.raises(ConfigError, match=r"DieVariation.size_scale=\[1.05, 0.95\]: the low end"):
        DieVariation(size_scale=[1.05, 0.95])
    with pytest.raises(ConfigError, match=r"ClutterVariation.count\[1\]=3 is out of range"):
        ClutterVariation(count=[0, 3])
    with pytest.raises(ConfigError, match=r"ClutterVariation.shapes\[0\]='cone' is not one of"):
        ClutterVariation(shapes=["cone"])
    from conftest import compose_app

    with pytest.raises(ConfigError, match=r"CameraVariation.jpeg_quality\[0\]=0 is out of range"):
        from omegaconf import OmegaConf

        OmegaConf.to_object(compose_app("collect", ["world.randomize.camera.jpeg_quality=[0,90]"]).world)


def test_draws_are_seeded_and_each_factor_draws_alone():
    cfg = _all_on().randomize
    a, b, c = (draw_variation(cfg, s) for s in (7, 7, 8))
    assert a == b and a.factors() == FACTORS
    assert all(getattr(a, f) != getattr(c, f) for f in FACTORS if f != "clutter" or a.clutter.objects)
    light_only = RandomizeConfig()
    light_only.light.enabled = True
    alone = draw_variation(light_only, 7)
    assert alone.factors() == ("light",) and alone.light == a.light  # same light with or without the rest
    d = draw_variation(cfg, 3)
    assert 0.0 <= d.die.yaw_deg <= 90.0 and 0.95 <= d.die.size_scale <= 1.05
    assert 60 <= d.camera.jpeg_quality <= 90 and 1 <= d.latency.periods <= 3
    assert d.mount.tilt_deg <= 2.0 and max(abs(v) for v in d.mount.offset_mm) <= 1.0
    counts = {len(draw_variation(cfg, s).clutter.objects) for s in range(40)}
    assert counts == {0, 1, 2}
    for s in range(40):
        for o in draw_variation(cfg, s).clutter.objects:  # outside the die's cell, with the clearance
            assert math.hypot(*o.offset_mm) - o.radius_mm >= 16.0 * 1.05 * math.sqrt(0.5) + 4.0 - 1e-9


# ----------------------------------------------------------------- each factor on the frame
@pytest.mark.parametrize("factor", ["die", "light", "table", "clutter", "mount"])
def test_each_factor_changes_the_frame_the_same_way_per_seed(varied, factor):
    nominal = _render(varied, Variation(seed=0))
    seeds = [s for s in range(1, 40) if factor != "clutter" or len(_only(varied, "clutter", s).clutter.objects) == 2]
    one, again, other = (_render(varied, _only(varied, factor, s)) for s in (seeds[0], seeds[0], seeds[1]))
    assert np.array_equal(one, again)
    assert _changed(one, nominal).mean() > 1e-3 and _changed(one, other).mean() > 1e-3
    assert np.array_equal(_render(varied, Variation(seed=0)), nominal)  # nominal restored exactly


def test_die_factor_changes_pixels_only_around_the_die(varied):
    nominal = _render(varied, Variation(seed=0))
    centre = _die_pixel(varied, [DIE[0], DIE[1], 8.0])
    px_per_mm = varied.intrinsics["fy"] / 206.0  # die mid-height is ~206 mm below the lens
    for seed in range(1, 6):
        v = _only(varied, "die", seed)
        changed = _changed(_render(varied, v), nominal, level=0)
        assert changed.any()
        # the die's half diagonal (11.9 mm at the largest size) plus a pixel of antialiasing
        assert _distance_map(changed.shape, centre)[changed].max() < 11.9 * px_per_mm + 2.0
    w, _, _, z = varied.data.mocap_quat[varied.model.body("die").mocapid[0]]  # the die as it lies
    assert np.rad2deg(2 * np.arctan2(z, w)) == pytest.approx(DIE[2] + v.die.yaw_deg)


def test_table_factor_leaves_the_die_and_clutter_factor_leaves_the_die_cell(varied):
    nominal = _render(varied, Variation(seed=0))
    die_face = cv2.erode((nominal.min(axis=2) > 200).astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    assert die_face.sum() > 300
    table = _render(varied, _only(varied, "table", 5))
    assert np.array_equal(table[die_face], nominal[die_face])  # no light bounces off the table onto the die
    assert _changed(table, nominal)[~die_face].mean() > 0.5
    centre = _die_pixel(varied, [DIE[0], DIE[1], 16.0])
    px_per_mm = varied.intrinsics["fy"] / 200.0  # px per mm at the table (the die top is ~199 mm below the lens)
    cell_px = (16.0 * math.sqrt(0.5) + 4.0) * px_per_mm  # die half diagonal + clearance, at the die top
    for seed in [s for s in range(1, 40) if _only(varied, "clutter", s).clutter.objects][:4]:
        cluttered = _render(varied, _only(varied, "clutter", seed))
        changed = _changed(cluttered, nominal, level=0)
        assert np.array_equal(cluttered[die_face], nominal[die_face])
        if changed.any():  # (an object may lie outside the view)
            assert _distance_map(changed.shape, centre)[changed].min() > cell_px - 3.0


def test_mount_error_moves_the_image_as_the_drawn_tilt_and_offset_predict(varied):
    """The die's image moves by the rotation and offset drawn, projected with the nominal camera."""
    _render(varied, Variation(seed=0))
    cam = varied.model.camera("endoscope").id
    pos, rot = varied.data.cam_xpos[cam].copy(), varied.data.cam_xmat[cam].reshape(3, 3).copy()
    tool = varied.data.xmat[varied.model.body("tool").id].reshape(3, 3).copy()
    nominal = _render(varied, Variation(seed=0))
    top = np.array([DIE[0], DIE[1], 16.0]) / 1000.0
    k = varied.intrinsics
    for seed in range(1, 6):
        m = _only(varied, "mount", seed).mount
        a, t = math.radians(m.tilt_axis_deg), math.radians(m.tilt_deg)
        axis = np.array([math.cos(a), math.sin(a), 0.0])  # camera frame
        skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        turn = np.eye(3) + math.sin(t) * skew + (1 - math.cos(t)) * skew @ skew  # Rodrigues
        new_rot = rot @ turn
        new_pos = pos + tool @ (np.asarray(m.offset_mm) / 1000.0)
        p0, p1 = rot.T @ (top - pos), new_rot.T @ (top - new_pos)
        expected = [np.array([k["cx"] + k["fx"] * p[0] / -p[2], k["cy"] - k["fy"] * p[1] / -p[2]]) for p in (p0, p1)]
        shifted = _render(varied, Variation(seed=seed, mount=m))
        moved = _white_centroid(shifted) - _white_centroid(nominal)
        assert np.linalg.norm(expected[1] - expected[0]) > 2.0 or m.tilt_deg < 0.3
        np.testing.assert_allclose(moved, expected[1] - expected[0], atol=0.6)


# ----------------------------------------------------------------- the sensor
def test_camera_factor_changes_the_pixels_but_no_geometry(varied):
    raw = _render(varied, Variation(seed=0))
    rng = np.random.default_rng(0)
    for seed in range(1, 5):
        d = _only(varied, "camera", seed).camera
        frame = apply_sensor(raw, SensorEffects(d.blur_sigma_px, d.gain, d.noise_std, d.jpeg_quality), rng)
        assert frame.shape == raw.shape and np.abs(frame.astype(int) - raw).mean() > 0.5
        np.testing.assert_allclose(_white_centroid(frame), _white_centroid(raw), atol=0.35)


def test_noise_gain_and_blur_do_what_they_say():
    flat = np.full((240, 320, 3), 100, np.uint8)
    noisy = apply_sensor(flat, SensorEffects(noise_std=4.0), np.random.default_rng(1))
    residual = noisy.astype(float) - 100.0
    assert abs(residual.mean()) < 0.05 and residual.std() == pytest.approx(4.0, rel=0.03)
    again = apply_sensor(flat, SensorEffects(noise_std=4.0), np.random.default_rng(1))
    assert np.array_equal(noisy, again)
    bright = apply_sensor(flat, SensorEffects(gain=1.3), np.random.default_rng(1))
    assert np.all(bright == 130) and np.all(apply_sensor(flat + 150, SensorEffects(gain=1.3), None) == 255)
    edge = np.zeros((64, 64, 3), np.uint8)
    edge[:, 32:] = 200
    blurred = apply_sensor(edge, SensorEffects(blur_sigma_px=2.0), None)[32, :, 0].astype(float) / 200.0
    width_px = np.interp(0.9, blurred[20:44], np.arange(20, 44)) - np.interp(0.1, blurred[20:44], np.arange(20, 44))
    assert width_px == pytest.approx(2.563 * 2.0, abs=0.3)  # 10-90 % rise of a Gaussian-blurred step


@pytest.mark.parametrize("quality", [60, 75, 90])
def test_mjpeg_frames_differ_from_the_render_as_jpeg_at_that_quality(varied, quality):
    raw = _render(varied, _only(varied, "table", 3))  # texture detail: JPEG has something to lose

    def psnr(image):
        mse = np.mean((image.astype(float) - raw.astype(float)) ** 2)
        return 10.0 * math.log10(255.0**2 / mse)

    ours = jpeg_roundtrip(raw, quality)
    buf = io.BytesIO()
    Image.fromarray(raw).save(buf, format="JPEG", quality=quality, subsampling=2)  # 4:2:0, as USB cameras
    pil = np.asarray(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))
    assert psnr(ours) == pytest.approx(psnr(pil), abs=0.3)
    assert 25.0 < psnr(ours) < 50.0


# ----------------------------------------------------------------- latency
def _rig(cfg: WorldConfig):
    world = SimWorld(cfg)
    clock = SimClock(world.lock, cfg.substep_s)
    robot = SimRobot(SimRobotConfig(), world, clock)
    camera = SimCamera(SimCameraConfig(), world, clock)
    return world, clock, robot, camera


@pytest.mark.parametrize("seed", [1, 4])
def test_latency_delivers_the_frame_of_n_camera_periods_ago(seed):
    """Oracle: a second rig without latency, rendered at the capture time the late frame reports."""
    late_cfg = WorldConfig()
    late_cfg.randomize.latency.enabled = True
    lw, lclock, lrobot, lcam = _rig(late_cfg)
    ow, oclock, orobot, ocam = _rig(WorldConfig())
    try:
        for world, robot in ((lw, lrobot), (ow, orobot)):
            world.place_die(255.0, 10.0, 0.0)
            robot.move_pose(BASE)
            robot.wait_idle(20)
        drawn = lw.vary(seed)["latency"]
        n, period = drawn["periods"], drawn["period_s"]
        for robot in (lrobot, orobot):
            robot.set_cart_lin_vel(40.0)
            robot.move_lin([255.0, 10.0, 60.0, 0.0, 90.0, 0.0])
        t_vary = lclock.now()
        lclock.sleep(0.9)
        reads = 0
        for _ in range(6):
            lclock.sleep(0.05)  # the loop's own rate (20 Hz), not the camera's
            now = lclock.now()
            frame = lcam.read()
            age = now - frame.t_s
            capture_k = round((frame.t_s - t_vary - drawn["phase_s"]) / period)
            assert n * period - 1e-9 <= age < (n + 1) * period + lclock.substep_s  # N to N+1 periods old
            assert abs(frame.t_s - (t_vary + drawn["phase_s"] + capture_k * period)) <= lclock.substep_s
            oclock.sleep(frame.t_s - oclock.now())  # the oracle at the capture time
            assert oclock.now() == pytest.approx(frame.t_s, abs=1e-9)
            earlier = ocam.read().image
            assert np.abs(frame.image.astype(int) - earlier).max() <= 1, "not the world of the capture time"
            assert _changed(frame.image, lw.render_endoscope()).any()  # the world has moved on since
            reads += 1
        assert reads == 6
    finally:
        for w in (lw, ow):
            w.close()


def test_camera_noise_is_reseeded_by_each_draw():
    cfg = WorldConfig()
    cfg.randomize.camera.enabled = True
    a_world, a_clock, _, a_cam = _rig(cfg)
    b_world, b_clock, _, b_cam = _rig(cfg)
    try:
        for _ in range(5):  # camera A has a history, camera B none
            a_clock.sleep(0.05)
            a_cam.read()
        b_clock.sleep(a_clock.now())
        for world in (a_world, b_world):
            world.place_die(255.0, 0.0, 0.0)
            world.vary(11)
        fa, fb = a_cam.read(), b_cam.read()
        assert np.array_equal(fa.image, fb.image)
        a_world.vary(12)
        assert not np.array_equal(a_cam.read().image, fa.image)
    finally:
        a_world.close()
        b_world.close()


def test_variation_dict_is_json_and_replays(varied):
    import json

    d = varied.vary(21)
    image = varied.render_endoscope()
    again = draw_variation(varied.cfg.randomize, 21, varied.cfg.die.size_mm)
    assert json.loads(json.dumps(d)) == json.loads(json.dumps(dataclasses.asdict(again)))
    varied.reset_variation()
    varied.vary(21)
    assert np.array_equal(varied.render_endoscope(), image)
