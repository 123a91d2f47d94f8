"""The yaw servoed from the die's image (issue 12): the edge angle, the committed turn, the closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from servonet.control import ControlConfig, ServoController, run_episode
from servonet.control.image_yaw import ImageYaw, ImageYawConfig, to_base_frame
from servonet.devices import Frame
from servonet.errors import ConfigError, PolicyError
from servonet.heads import DIRECTION, HeadSpec
from servonet.kinematics import euler_xyz_to_matrix, fold_yaw_deg, inverse_kinematics, yaw_deg, yawed_pose
from servonet.rig import open_rig
from servonet.vision import detect_die
from servonet.vision.config import DieDetectConfig

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
BASE = [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]
IMG = np.zeros((4, 4, 3), np.uint8)
SEED_Q = np.array([0.0, -7.93, 36.36, 0.0, -28.43, 0.0])
_REF = euler_xyz_to_matrix([0.0, 90.0, 0.0])


def _tool_yaw(euler) -> float:
    return yaw_deg(euler_xyz_to_matrix(np.asarray(euler, float)), _REF)


@pytest.fixture(scope="module")
def world():
    from servonet.sim import SimWorld, WorldConfig

    w = SimWorld(WorldConfig())
    yield w
    w.close()


# ---------------------------------------------------------------- the edge angle
@pytest.mark.parametrize("z_mm", [190.0, 100.0, 40.0, 17.0])
def test_the_edge_angle_is_the_tool_yaw_past_the_die_faces(world, z_mm):
    """Oracle: the sim's die yaw and the tool's yaw (FK); the angle grows with the tool's turn."""
    offsets = [(0.0, 0.0), (8.0, 0.0), (0.0, -8.0)] if z_mm >= 40.0 else [(0.0, 0.0), (1.0, -1.0)]
    errors = []
    for dx, dy in offsets:
        for die_yaw, tool_yaw in [(0.0, 0.0), (10.0, 0.0), (40.0, 0.0), (-30.0, 20.0), (75.0, -15.0), (25.0, 20.0)]:
            world.set_joints(
                inverse_kinematics(yawed_pose(np.r_[255.0 + dx, dy, z_mm, 0.0, 90.0, 0.0], tool_yaw), SEED_Q)
            )
            world.place_die(255.0, 0.0, die_yaw)
            seen = detect_die(world.render_endoscope(), DieDetectConfig())
            assert seen is not None and not seen.on_border
            errors.append(float(fold_yaw_deg(seen.angle_deg - (tool_yaw - die_yaw))))
    assert np.max(np.abs(errors)) < 0.25, errors


def test_a_die_cut_by_the_border_is_flagged(world):
    world.set_joints(inverse_kinematics(np.array([255.0, 9.0, 17.0, 0.0, 90.0, 0.0]), SEED_Q))
    world.place_die(255.0, 0.0, 20.0)
    seen = detect_die(world.render_endoscope(), DieDetectConfig())
    assert seen is not None and seen.on_border


# ---------------------------------------------------------------- the committed turn
def test_the_turn_commits_to_one_aligned_yaw_and_decays_at_k():
    cfg = ImageYawConfig(enabled=True, gain_per_s=4.0, max_deg_s=60.0)
    servo = ImageYaw(cfg)
    assert servo.rate_deg_s(None, 0.0) == 0.0  # nothing seen yet: no turn
    assert servo.rate_deg_s(30.0, 0.0) == pytest.approx(-60.0)  # 30 past the faces: -K 30, capped at 60
    assert servo.rate_deg_s(None, -25.0) == pytest.approx(-4.0 * 5.0)  # unseen: the commitment (-30) holds
    assert servo.rate_deg_s(3.0, -28.0) == pytest.approx(-4.0 * 3.0)  # seen again: 3 past, now -31
    # a die near 45 deg: the folded angle flips sign from frame to frame, the turn does not
    servo.reset()
    rates = [servo.rate_deg_s(a, 0.0) for a in (44.8, -44.9, 44.95, -44.7)]
    assert rates[0] == pytest.approx(-60.0) and all(r == pytest.approx(-60.0) for r in rates)
    assert servo.target_deg == pytest.approx(-45.3)  # the last one's equivalent on the first one's side
    # noisy readings cannot walk the commitment out of the checked range (+-45 + hysteresis)
    servo.reset()
    for angle in (30.0, -30.0, 40.0, -40.0, 35.0):
        servo.rate_deg_s(angle, 0.0)
        assert abs(servo.target_deg) <= 45.0 + cfg.hysteresis_deg
    shifted = ImageYaw(ImageYawConfig(enabled=True, goal_angle_deg=3.0))
    assert shifted.rate_deg_s(3.0, 0.0) == 0.0  # the goal angle is where the fingers are parallel
    for bad in ({"gain_per_s": 0.0}, {"max_deg_s": -1.0}, {"goal_angle_deg": 50.0}, {"hysteresis_deg": 30.0}):
        with pytest.raises(ConfigError):
            ImageYawConfig(**bad)


def test_a_blob_too_small_to_read_does_not_commit():
    import cv2

    def square(side_px: float) -> np.ndarray:
        img = np.zeros((240, 320, 3), np.uint8)
        box = cv2.boxPoints(((160.0, 120.0), (side_px, side_px), 20.0)).astype(np.int32)
        return cv2.fillPoly(img, [box], (255, 255, 255))

    cfg = ImageYawConfig(enabled=True)
    for side, want in ((12.0, 0.0), (40.0, -cfg.max_deg_s)):  # 144 px² < min_area_px; 1600 px²: 20 deg past
        servo = ImageYaw(cfg)
        seen = detect_die(square(side), cfg.detect)
        assert servo.apply(np.zeros(6), seen, 0.0, 0.0)[1] == pytest.approx(want)
        assert (servo.target_deg is None) == (want == 0.0)
    cut = np.roll(square(40.0), 150, axis=1)  # the same square, its outline cut by the right border
    servo = ImageYaw(cfg)
    assert servo.apply(np.zeros(6), detect_die(cut, cfg.detect), 0.0, 0.0)[1] == 0.0 and servo.target_deg is None


def test_outputs_in_the_working_yaw_frame_are_turned_to_the_base():
    np.testing.assert_allclose(to_base_frame(np.array([1.0, 0.0, -2.0]), 90.0), [0.0, 1.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(to_base_frame(np.array([1.0, 1.0, 0.0]), -45.0), [np.sqrt(2), 0.0, 0.0], atol=1e-12)
    v = np.array([0.3, -0.4, -0.8])
    assert np.array_equal(
        ImageYaw(ImageYawConfig()).apply(np.r_[v, 0, 0, 0], detect_die(IMG, DieDetectConfig()), 30.0, 30.0)[0][:3], v
    )


def test_a_tick_turns_the_networks_output_by_the_tool_yaw_and_turns_only_while_moving(world):
    cfg = ControlConfig()
    cfg.image_yaw.enabled = True
    out = np.array([0.6, 0.0, -0.8, 0.0, 0.0, 0.0])  # toward +x of the working yaw's frame, descending
    loop = ServoController({"coarse": type("Fixed", (), {"predict": lambda self, image: out})()}, cfg)
    working = inverse_kinematics(np.array(BASE), SEED_Q)
    world.set_joints(working)
    world.place_die(255.0, 0.0, 0.0)
    loop.tick(working, Frame(world.render_endoscope(), 0.0, 0), None, 0.0)  # the working orientation
    turned = inverse_kinematics(yawed_pose(np.array(BASE), 30.0), SEED_Q)
    world.set_joints(turned)
    world.place_die(255.0, 0.0, 22.0)  # its faces 8 deg behind the fingers
    rec = loop.tick(turned, Frame(world.render_endoscope(), 0.05, 1), None, 0.05).record
    heading = np.degrees(np.arctan2(rec["twist_vy_mm_s"], rec["twist_vx_mm_s"]))
    assert heading == pytest.approx(30.0, abs=1e-6)  # the base frame: turned with the tool
    assert rec["twist_wz_deg_s"] == pytest.approx(-cfg.image_yaw.gain_per_s * 8.0, abs=1.0)
    assert abs(rec["twist_wx_deg_s"]) < 1.0 and abs(rec["twist_wy_deg_s"]) < 1.0  # the tilt hold only
    # a frame taken 0.05 s ago, before the turn: its network output is in the frame of the tool as it was
    late = ServoController({"coarse": type("Fixed", (), {"predict": lambda self, image: out})()}, cfg)
    world.set_joints(working)
    world.place_die(255.0, 0.0, 25.0)
    old_frame = Frame(world.render_endoscope(), 0.0, 0)  # the die's faces 25 deg ahead of the fingers then
    late.tick(working, old_frame, None, 0.0)
    rec = late.tick(turned, old_frame, None, 0.05).record
    assert np.degrees(np.arctan2(rec["twist_vy_mm_s"], rec["twist_vx_mm_s"])) == pytest.approx(0.0, abs=1e-6)
    assert rec["twist_wz_deg_s"] == pytest.approx(-cfg.image_yaw.gain_per_s * 5.0, abs=0.5)  # 5 past at 30 now
    world.set_joints(turned)
    world.place_die(255.0, 0.0, 22.0)
    still = ServoController({"coarse": type("Blank", (), {"predict": lambda self, image: np.zeros(6)})()}, cfg)
    rec = still.tick(turned, Frame(world.render_endoscope(), 0.0, 0), None, 0.0).record
    assert rec["twist_wz_deg_s"] == 0.0  # no target, no motion: not even a turn


def test_a_policy_trained_with_rotation_is_refused_under_the_image_yaw():
    class Turning:
        head = HeadSpec(DIRECTION, yaw=True)

        def predict(self, image):
            return np.zeros(6)

    cfg = ControlConfig()
    cfg.image_yaw.enabled = True
    with pytest.raises(PolicyError, match=r"coarse policy .*trained with rotation.*control\.image_yaw\.enabled=false"):
        ServoController({"coarse": Turning()}, cfg)


# ---------------------------------------------------------------- closed loop on the sim
class WorkingFrameOracle:
    """A network trained at the working yaw: the true unit direction in the frame of a tool that did not turn.

    That is the base frame turned by minus the tool's yaw; its angular outputs are noise.
    """

    head = HeadSpec(DIRECTION)

    def __init__(self, rig, die, z_a_mm: float):
        self.rig, self.die, self.z_a = rig, die, z_a_mm

    def predict(self, image):
        pose = np.asarray(self.rig.robot.pose(), dtype=float)
        d = np.array([self.die[0], self.die[1], self.z_a]) - pose[:3]
        a = np.radians(_tool_yaw(pose[3:]))
        working = np.array([[np.cos(a), np.sin(a), 0.0], [-np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]) @ d
        return np.r_[working / np.linalg.norm(working), 0.3, -0.2, 0.9]


@pytest.mark.slow  # two fast-law descents on the sim (~6 s)
def test_the_loop_turns_the_fingers_to_the_die_from_its_image_and_lands_on_it():
    cfg = ControlConfig(direction_law="fk_height", success_yaw_threshold_deg=1.0, dt_s=1 / 30)  # two_network_fk
    cfg.offset.gain_per_s, cfg.offset.min_linear_mm_s, cfg.offset.aim_below_mm = 5.0, 20.0, 0.01
    cfg.image_yaw.enabled = True
    for die, aligned in [((262.0, -12.0, 67.0), -23.0), ((248.0, 10.0, 44.0), 44.0)]:
        with open_rig(SIM) as rig:
            oracle = WorkingFrameOracle(rig, die, cfg.arrival_z_mm)
            res = run_episode(rig, {"coarse": oracle, "refine": oracle}, cfg, start_pose=BASE, die=die)
        s, df = res.summary, res.steps
        assert s["stop_reason"] == "reached" and s["final_error_mm"] < 0.3, s
        assert s["final_yaw_error_deg"] < 0.3 and s["max_joint_speed_ratio"] <= 1.0
        yaw = np.array([_tool_yaw(e) for e in df[["tcp_alpha_deg", "tcp_beta_deg", "tcp_gamma_deg"]].to_numpy()])
        assert yaw[-1] == pytest.approx(aligned, abs=0.3)  # the nearest parallel yaw, one way (no flip at 44)
        assert np.all(np.diff(np.sign(yaw[np.abs(yaw) > 1.0])) == 0)
        euler = df[["tcp_alpha_deg", "tcp_beta_deg", "tcp_gamma_deg"]].to_numpy()
        down = np.array([euler_xyz_to_matrix(e)[:, 0] for e in euler])  # the camera axis (tool x)
        tilt = np.degrees(np.arccos(np.clip(-down[:, 2], -1, 1)))
        assert tilt[-1] < 0.05  # the x, y rotations held from FK while the image yaw turns the tool
        wz = df["twist_wz_deg_s"].to_numpy()
        assert np.abs(wz[:3]).max() == pytest.approx(cfg.image_yaw.max_deg_s)  # far: the cap
        left = np.abs(yaw - aligned)
        # below the cap and above the edge angle's resolution (minAreaRect on the pixel outline: a die
        # ~50-100 px wide reads a turn under ~0.5 deg as none, so the last few tenths stall)
        fit = (np.abs(wz) < 0.95 * cfg.image_yaw.max_deg_s) & (left > 1.0) & (df["branch"] == "cnn").to_numpy()
        assert fit.sum() >= 8
        rate = -np.polyfit(df["t_s"].to_numpy()[fit], np.log(left[fit]), 1)[0]
        assert rate == pytest.approx(cfg.image_yaw.gain_per_s, rel=0.15)
