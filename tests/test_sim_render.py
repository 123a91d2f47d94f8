"""What the endoscope sees: the grid corners from the base pose, the close-up at arrival."""

import cv2
import mujoco
import numpy as np
import pytest
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ConfigAttributeError

from conftest import compose_app
from servonet.errors import ConfigError
from servonet.kinematics import inverse_kinematics
from servonet.sim import SimWorld, WorldConfig
from servonet.sim.mjcf import ARM_GEOM_GROUP, ENDOSCOPE_CAMERA, SCENE_CAMERA

BASE = [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]


def white_blob(image):
    """Largest bright-white component: area (px), centroid (cx, cy), bbox; None if absent."""
    mask = (image.min(axis=2) > 200).astype(np.uint8)
    n, _, stats, centroids = cv2.connectedComponentsWithStats(mask)
    if n < 2:
        return None
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, w, h, area = stats[k]
    return {"area": int(area), "cx": centroids[k][0], "cy": centroids[k][1], "bbox": (x, y, w, h)}


@pytest.fixture(scope="module")
def world():
    w = SimWorld(WorldConfig())
    yield w
    w.close()


def _at(world, pose):
    world.set_joints(inverse_kinematics(pose, np.zeros(6)))


@pytest.mark.parametrize("x_mm,y_mm", [(235, -65), (235, 65), (275, -65), (275, 65)])
def test_base_view_shows_each_grid_corner_in_its_quadrant(world, x_mm, y_mm):
    _at(world, BASE)
    world.place_die(x_mm, y_mm, 0.0)
    image = world.render_endoscope()
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    blob = white_blob(image)
    assert blob is not None, "die not visible"
    x, y, w, h = blob["bbox"]
    assert x > 0 and y > 0 and x + w < 640 and y + h < 480, "die touches the image border"
    assert 300 < blob["area"] < 5000  # a whole 16 mm face at ~200 mm, not a sliver
    # Image right = base +y; image up = base -x (towards the robot).
    assert (blob["cx"] > 320) == (y_mm > 0)
    assert (blob["cy"] > 240) == (x_mm > 255)


@pytest.mark.parametrize("x_mm,y_mm", [(255, 0), (235, -65)])
def test_arrival_close_up_is_centred_between_fingertips(world, x_mm, y_mm):
    _at(world, [x_mm, y_mm, 17.0, 0.0, 90.0, 0.0])
    world.place_die(x_mm, y_mm, 0.0)
    image = world.render_endoscope()
    blob = white_blob(image)
    assert blob is not None
    assert abs(blob["cx"] - 319.5) < 0.02 * 640 and abs(blob["cy"] - 239.5) < 0.02 * 480
    assert blob["area"] > 0.25 * 640 * 480
    # Five dark pips inside the face.
    x, y, w, h = blob["bbox"]
    face = image[y : y + h, x : x + w]
    pips = (face.max(axis=2) < 80).astype(np.uint8)
    _n, _, stats, _ = cv2.connectedComponentsWithStats(pips)
    assert sum(stats[1:, cv2.CC_STAT_AREA] > 200) == 5
    # Fingertips (blue) at the top and bottom edges, not over the face.
    blue = image[..., 2].astype(int) - image[..., 0] > 40
    assert blue[:15].mean() > 0.1 and blue[-15:].mean() > 0.1
    assert blue[y : y + h, x : x + w].mean() < 0.01


def test_intrinsics_project_the_die_where_it_renders(world):
    """A pinhole projection with the reported fx, fy, cx, cy lands on the rendered die."""
    world.set_joints(np.zeros(6))
    world.place_die(235.0, 40.0, 0.0)
    blob = white_blob(world.render_endoscope())
    cam = world.model.camera("endoscope").id
    pos, rot = world.data.cam_xpos[cam], world.data.cam_xmat[cam].reshape(3, 3)
    p = rot.T @ (np.array([0.235, 0.040, 0.016]) - pos)  # x right, y up, looks along -z
    intr = world.intrinsics
    u = intr["cx"] + intr["fx"] * p[0] / -p[2]
    v = intr["cy"] - intr["fy"] * p[1] / -p[2]
    assert abs(blob["cx"] - u) < 1.5 and abs(blob["cy"] - v) < 1.5


def test_no_die_no_blob(world):
    """No die, no blob (seeded world variation: tests/test_sim_variation.py)."""
    _at(world, BASE)
    world.remove_die()
    assert white_blob(world.render_endoscope()) is None


@pytest.mark.parametrize(
    "pose",
    [
        BASE,
        [210.0, -65.0, 17.0, 0.0, 90.0, 0.0],
        [250.0, 65.0, 40.0, 0.0, 90.0, 0.0],
        [255.0, 0.0, 100.0, 0.0, 90.0, 0.0],
        [255.0, 0.0, 190.0, 10.0, 100.0, -30.0],
        [250.0, 65.0, 100.0, 0.0, 80.0, 30.0],
    ],
)
def test_endoscope_skips_the_arm_without_changing_a_pixel(world, pose):
    """The arm's geom group is off in the endoscope view only; it is never in that view."""
    _at(world, pose)
    world.place_die(pose[0], pose[1], 15.0)
    e = world.cfg.endoscope
    with_arm = world._render(ENDOSCOPE_CAMERA, e.height_px, e.width_px, None)
    assert np.array_equal(world.render_endoscope(), with_arm)


def test_scene_camera_shows_the_arm(world):
    _at(world, BASE)
    s = world.cfg.scene_camera
    no_arm = mujoco.MjvOption()
    no_arm.geomgroup[ARM_GEOM_GROUP] = 0
    without_arm = world._render(SCENE_CAMERA, s.height_px, s.width_px, no_arm)
    changed = np.abs(world.render_scene().astype(int) - without_arm).max(axis=2) > 0
    assert changed.mean() > 0.02


def _render_cfg(overrides):
    return compose_app("render", overrides)  # every schema the root's defaults name (paths too)


def test_render_cli_writes_png(tmp_path):
    from servonet.cli.render import render

    out = tmp_path / "view.png"
    cfg = _render_cfg([f"out={out}", "view=both", "die=[255,0,0]"])
    written = render(cfg)
    assert [p.name for p in written] == ["view.png", "view_scene.png"]
    image = cv2.imread(str(out))
    assert image.shape == (480, 640, 3)


def test_render_cli_errors(tmp_path):
    from servonet.cli.render import render

    with pytest.raises(ConfigError, match="cannot be rendered"):
        render(_render_cfg([f"out={tmp_path}/x.png", "pose=[600,0,190,0,90,0]", "die=null"]))
    with pytest.raises(ConfigCompositionException, match=r"^Could not override 'world\.bogus'") as failed:
        _render_cfg(["world.bogus=1"])
    assert isinstance(failed.value.__cause__, ConfigAttributeError)
    assert str(failed.value.__cause__).startswith("Key 'bogus' not in 'WorldConfig'")


def test_untextured_table_option_keeps_the_die_visible():
    cfg = WorldConfig()
    cfg.table.builtin = "none"
    w = SimWorld(cfg)
    try:
        _at(w, BASE)
        w.place_die(275.0, 65.0, 0.0)
        image = w.render_endoscope()
        blob = white_blob(image)
        assert blob is not None and blob["cx"] > 320 and blob["cy"] > 240
        table = image[200:280, 200:260].reshape(-1, 3)  # plain table: (almost) one colour
        assert table.std(axis=0).max() < 6.0
    finally:
        w.close()
