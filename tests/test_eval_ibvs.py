"""The IBVS peer: die detection on sim renders, the teach step, a closed-loop episode."""

from __future__ import annotations

import numpy as np
import pytest

from servonet.evaluation.baselines import IBVSConfig
from servonet.evaluation.ibvs import IBVSPolicy, adaptive_gain, detect_die
from servonet.kinematics import inverse_kinematics

BASE_SEED_Q = np.array([0.0, -7.93, 36.36, 0.0, -28.43, 0.0])


@pytest.fixture(scope="module")
def world():
    from servonet.sim import SimWorld, WorldConfig

    w = SimWorld(WorldConfig())
    yield w
    w.close()


def _view(world, pose, die):
    world.set_joints(inverse_kinematics(np.array(pose, float), BASE_SEED_Q))
    if die is None:
        world.remove_die()
    else:
        world.place_die(*die)
    return world.render_endoscope()


def test_detect_die_centroid_and_area_follow_geometry(world):
    cfg = IBVSConfig()
    fx = world.intrinsics["fx"]
    centred = detect_die(_view(world, [255, 0, 190, 0, 90, 0], (255, 0, 0)), cfg)
    assert abs(centred.u_px - 320) < 3 and abs(centred.v_px - 240) < 3
    # depth of the die's top face: TCP z + 26 mm lens offset - 16 mm die
    side_px = np.sqrt(centred.area_px)
    assert side_px == pytest.approx(fx * 16.0 / 200.0, rel=0.08)
    near = detect_die(_view(world, [255, 0, 100, 0, 90, 0], (255, 0, 0)), cfg)
    assert near.area_px / centred.area_px == pytest.approx((200.0 / 110.0) ** 2, rel=0.1)
    shifted = detect_die(_view(world, [255, 0, 190, 0, 90, 0], (265, 0, 0)), cfg)
    assert np.hypot(shifted.u_px - centred.u_px, shifted.v_px - centred.v_px) == pytest.approx(fx * 10 / 200, rel=0.1)
    assert detect_die(_view(world, [255, 0, 190, 0, 90, 0], None), cfg) is None


def test_adaptive_gain_limits():
    cfg = IBVSConfig(gain_zero=4.0, gain_inf=0.5, gain_slope=30.0)
    assert adaptive_gain(0.0, cfg) == pytest.approx(4.0)
    assert adaptive_gain(1e3, cfg) == pytest.approx(0.5)
    eps = 1e-6
    assert (adaptive_gain(eps, cfg) - adaptive_gain(0.0, cfg)) / eps == pytest.approx(-30.0, rel=1e-3)


def test_ibvs_teach_and_closed_loop_episode():
    from conftest import compose_app
    from servonet.control import run_episode
    from servonet.evaluation.config import ScenarioConfig
    from servonet.evaluation.plan import control_for
    from servonet.rig import open_rig

    cfg = compose_app("evaluate", ["baseline=ibvs", "out=unused", "control.gains.coarse.linear_mm_s=40"])
    control = control_for(cfg, ScenarioConfig())
    with open_rig(cfg) as rig:
        ibvs = IBVSPolicy.teach(rig, IBVSConfig(), np.array([255.0, 0.0, 17.0, 0.0, 90.0, 0.0]), settle_s=0.05)
        # the teach step measures the goal depth from the area change alone: lens 26 mm above the
        # TCP at z_a = 17 mm, die top at 16 mm -> 27 mm
        assert ibvs.depth_goal_mm == pytest.approx(27.0, rel=0.1)
        # blank view -> no motion
        rig.clear_target()
        assert np.all(ibvs.predict(rig.camera.read().image) == 0.0)
        result = run_episode(
            rig,
            ibvs,
            control,
            start_pose=np.array([255.0, 0.0, 100.0, 0.0, 90.0, 0.0]),
            die=(237.0, -6.0, 0.0),
            max_duration_s=20.0,
        )
    s = result.summary
    assert s["reached"] and s["final_error_mm"] < 0.3
    # the path bends toward the die: the TCP moved ~9.2 mm sideways while descending 83 mm
    assert s["path_length_mm"] == pytest.approx(np.hypot(83.0, np.hypot(7.0, 6.0)), rel=0.05)
