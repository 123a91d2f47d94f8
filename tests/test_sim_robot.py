"""The kinematic Meca500: MovePose, MoveLin, MoveJointsVel, limits, timeout, error codes."""

import numpy as np
import pytest

from servonet.devices import Robot
from servonet.errors import RobotError
from servonet.kinematics import MECA500, forward_kinematics, inverse_kinematics
from servonet.sim import SimClock, SimRobot, SimRobotConfig, SimWorld, WorldConfig

BASE = [255.0, 0.0, 190.0, 0.0, 90.0, 0.0]


@pytest.fixture(scope="module")
def world():
    w = SimWorld(WorldConfig())
    yield w
    w.close()


@pytest.fixture
def make(world):
    robots = []

    def _make(**overrides):
        cfg = SimRobotConfig(**overrides)
        clock = SimClock(world.lock, substep_s=0.002)
        robots.append(SimRobot(cfg, world, clock))
        return robots[-1], clock

    yield _make
    for robot in robots:
        robot.close()


def _dist_to_segment(p, a, b):
    ab = b - a
    s = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


def test_implements_the_protocol(make):
    robot, _ = make()
    assert isinstance(robot, Robot)


def test_move_pose_reaches_target_within_joint_speeds(make, world):
    robot, clock = make(joint_vel_limit_percent=50.0)
    robot.move_pose(BASE)
    peaks = np.zeros(6)
    while not robot.is_idle():
        clock.sleep(0.01)
        peaks = np.maximum(peaks, np.abs(robot.joint_vel_deg_s()))
    np.testing.assert_allclose(robot.pose()[:3], BASE[:3], atol=1e-9)
    np.testing.assert_allclose(world.tcp_pose()[:3], BASE[:3], atol=1e-9)  # world follows
    assert np.all(peaks <= 0.5 * MECA500.joint_speed_limits_deg_s + 1e-6)
    assert np.max(peaks / (0.5 * MECA500.joint_speed_limits_deg_s)) > 0.3  # it did move fast


@pytest.mark.parametrize(
    "start,goal",
    [
        (BASE, [215.0, -40.0, 60.0, 0.0, 90.0, 0.0]),
        ([255.0, 0.0, 300.0, 0.0, 90.0, 0.0], BASE),  # crosses the q5 = 0 wrist singularity
    ],
)
def test_move_lin_is_a_straight_line_at_the_commanded_speed(make, start, goal):
    speed, acc = 40.0, 200.0
    robot, clock = make(cart_lin_acc_mm_s2=acc)
    robot.move_pose(start)
    robot.wait_idle(10.0)
    robot.set_cart_lin_vel(speed)
    t0 = clock.now()
    robot.move_lin(goal)
    points, speeds = [], []
    while not robot.is_idle():
        clock.sleep(0.01)
        points.append(forward_kinematics(robot.joints_deg())[:3, 3])
        speeds.append(np.linalg.norm(robot.cart_vel()[:3]))
    duration = clock.now() - t0
    points, speeds = np.array(points), np.array(speeds)
    a, b = np.array(start[:3]), np.array(goal[:3])
    err = _dist_to_segment(points, a, b)
    assert err.max() < 0.1
    np.testing.assert_allclose(points[-1], b, atol=1e-6)
    length = np.linalg.norm(b - a)
    assert duration == pytest.approx(length / speed + speed / acc, abs=0.02)
    plateau = speeds[len(speeds) // 3 : 2 * len(speeds) // 3]
    np.testing.assert_allclose(plateau, speed, rtol=0.01)
    assert speeds.max() < speed * 1.01


def test_unreachable_pose_sets_error_1016_until_reset(make):
    robot, _ = make()
    with pytest.raises(RobotError) as info:
        robot.move_pose([600.0, 0.0, 190.0, 0.0, 90.0, 0.0])
    assert info.value.code == 1016
    assert robot.status().error_code == 1016
    with pytest.raises(RobotError) as blocked:
        robot.move_pose(BASE)
    assert blocked.value.code == 1016
    with pytest.raises(RobotError):
        robot.move_joints_vel(np.ones(6))
    robot.reset_error()
    robot.move_pose(BASE)
    robot.wait_idle(10.0)
    with pytest.raises(RobotError) as lin:
        robot.move_lin([600.0, 0.0, 190.0, 0.0, 90.0, 0.0])
    assert lin.value.code == 1016


def test_move_joints_vel_saturates_at_scaled_speed_limits(make):
    robot, clock = make(joint_vel_limit_percent=40.0)
    limit = 0.4 * MECA500.joint_speed_limits_deg_s
    cmd = np.array([500.0, -500.0, 20.0, 500.0, -500.0, 1000.0])
    peaks = np.zeros(6)
    for _ in range(30):  # 0.6 s at 20 ms
        robot.move_joints_vel(cmd)
        for _ in range(4):
            clock.sleep(0.005)
            peaks = np.maximum(peaks, np.abs(robot.joint_vel_deg_s()))
    np.testing.assert_allclose(peaks, np.minimum(np.abs(cmd), limit), rtol=1e-9)
    robot.stop()


def test_move_joints_vel_is_acceleration_limited(make):
    robot, clock = make()
    robot.move_joints_vel([100.0, 0, 0, 0, 0, 0])
    clock.sleep(0.04)
    # 600 deg/s^2 * 0.04 s = 24 deg/s, not the commanded 100.
    assert robot.joint_vel_deg_s()[0] == pytest.approx(24.0, abs=1e-6)
    robot.stop()


def test_move_joints_vel_halts_before_joint_limit_without_error(make):
    hi = MECA500.joint_limits_deg[0, 1]
    robot, clock = make(initial_joints_deg=[hi - 20.0, 0, 0, 0, 0, 0], joint_limit_margin_deg=0.5)
    for _ in range(100):  # 2 s of 150 deg/s commands, far past the limit
        robot.move_joints_vel([150.0, 0, 0, 0, 0, 0])
        clock.sleep(0.02)
    q1 = robot.joints_deg()[0]
    assert hi - 0.5 - 1e-9 <= q1 + 1e-12 and q1 <= hi - 0.5 + 1e-9
    assert robot.joint_vel_deg_s()[0] == 0.0
    assert robot.status().error_code is None


def test_velocity_timeout_decelerates_to_zero(make):
    robot, clock = make(vel_timeout_s=0.05)
    robot.move_joints_vel([0, 0, 0, 0, 0, 60.0])  # one command, then silence
    samples = []
    for _ in range(40):
        clock.sleep(0.005)
        samples.append(robot.joint_vel_deg_s()[5])
    samples = np.array(samples)
    # Accelerates (2000 deg/s^2) for the 50 ms timeout, then ramps down to zero.
    assert samples[:8].max() == pytest.approx(60.0)
    assert samples[-1] == 0.0 and robot.is_idle()
    # Ramp down lasts 60/2000 = 30 ms: zero from ~80 ms on.
    assert samples[int(0.085 / 0.005)] == 0.0 and samples[int(0.06 / 0.005)] > 0.0
    with pytest.raises(RobotError):
        robot.set_vel_timeout(0.0005)
    with pytest.raises(RobotError):
        robot.set_vel_timeout(1.5)


def test_longer_timeout_keeps_moving(make):
    robot, clock = make()
    robot.set_vel_timeout(0.3)
    robot.move_joints_vel([0, 0, 0, 0, 0, 60.0])
    clock.sleep(0.2)
    assert robot.joint_vel_deg_s()[5] == pytest.approx(60.0)
    clock.sleep(0.3)
    assert robot.joint_vel_deg_s()[5] == 0.0


def test_cart_vel_matches_finite_difference_of_pose(make):
    robot, clock = make()
    robot.move_pose(BASE)
    robot.wait_idle(10)
    robot.set_cart_lin_vel(20.0)
    robot.move_lin([240.0, 30.0, 150.0, 0.0, 90.0, 0.0])
    clock.sleep(1.0)
    p0, v = robot.pose()[:3], robot.cart_vel()
    clock.sleep(0.002)
    p1 = robot.pose()[:3]
    np.testing.assert_allclose((p1 - p0) / 0.002, v[:3], atol=0.05)
    assert np.linalg.norm(v[:3]) == pytest.approx(20.0, rel=1e-3)


def test_move_lin_velocity_is_exact_at_a_coarse_substep(world):
    """Labels come from cart_vel: its direction must not depend on the clock substep."""
    clock = SimClock(world.lock, substep_s=1 / 30)
    robot = SimRobot(SimRobotConfig(), world, clock)
    try:
        robot.move_pose(BASE)
        robot.wait_idle(20)
        robot.set_cart_lin_vel(120.0)
        goal = np.array([215.0, -60.0, 17.0])
        robot.move_lin([*goal, 0.0, 90.0, 0.0])
        line = (goal - np.asarray(BASE[:3])) / np.linalg.norm(goal - np.asarray(BASE[:3]))
        worst_dir, worst_w = 0.0, 0.0
        while not robot.is_idle():
            clock.sleep(1 / 30)
            v = robot.cart_vel()
            if np.linalg.norm(v[:3]) > 60.0:
                worst_dir = max(worst_dir, np.linalg.norm(v[:3] / np.linalg.norm(v[:3]) - line))
            worst_w = max(worst_w, np.linalg.norm(v[3:]))
        assert worst_dir < 1e-5
        assert worst_w < 1e-3  # deg/s: orientation is constant, far below eta_2 = 0.1
    finally:
        robot.close()


def test_wait_idle_timeout_and_pause(make):
    robot, clock = make()
    robot.move_pose([255.0, 60.0, 40.0, 0.0, 90.0, 0.0])
    with pytest.raises(RobotError, match="timed out"):
        robot.wait_idle(0.05)
    robot.pause_motion()
    q = robot.joints_deg()
    clock.sleep(0.1)
    np.testing.assert_array_equal(robot.joints_deg(), q)
    robot.resume_motion()
    robot.wait_idle(10)
    expected = inverse_kinematics([255.0, 60.0, 40.0, 0.0, 90.0, 0.0], np.zeros(6))
    np.testing.assert_allclose(robot.joints_deg(), expected, atol=1e-6)


def test_encoder_noise_is_seeded(make):
    a, _ = make(encoder_noise_deg=0.01, seed=3)
    b, _ = make(encoder_noise_deg=0.01, seed=3)
    qa, qb = a.joints_deg(), b.joints_deg()
    np.testing.assert_array_equal(qa, qb)
    assert 0 < np.abs(qa).max() < 0.1
    np.testing.assert_array_equal(a.target_joints_deg(), np.zeros(6))


def test_world_follows_a_queued_move_without_robot_reads(make, world):
    robot, clock = make()
    robot.move_pose(BASE)
    robot.wait_idle(10)
    robot.set_cart_lin_vel(20.0)
    robot.move_lin([255.0, 0.0, 90.0, 0.0, 90.0, 0.0])
    clock.sleep(2.0)
    z_world = world.tcp_pose()[2]  # the world's sync hook evaluates the move
    # 2 s at 20 mm/s with a 0.1 s ramp (200 mm/s^2): 190 - (20*2 - 20*0.1/2) = 151 mm.
    assert z_world == pytest.approx(151.0, abs=1e-6)
    np.testing.assert_allclose(robot.pose()[:3], world.tcp_pose()[:3], atol=1e-9)


def test_pause_resume_continues_where_it_stopped(make):
    robot, clock = make()
    robot.move_pose(BASE)
    robot.wait_idle(10)
    robot.set_cart_lin_vel(20.0)
    t0 = clock.now()
    robot.move_lin([255.0, 0.0, 90.0, 0.0, 90.0, 0.0])
    clock.sleep(1.0)
    robot.pause_motion()
    z_paused = robot.pose()[2]
    clock.sleep(0.5)
    assert robot.pose()[2] == pytest.approx(z_paused, abs=1e-9)
    assert robot.status().paused and not robot.is_idle()
    robot.resume_motion()
    clock.sleep(0.01)
    assert abs(robot.pose()[2] - z_paused) < 0.25  # no jump on resume
    robot.wait_idle(20)
    assert clock.now() - t0 == pytest.approx(100.0 / 20.0 + 20.0 / 200.0 + 0.5, abs=0.01)


def test_move_joints_and_joint_limit_error_1007(make):
    robot, _clock = make()
    goal = np.array([10.0, -20.0, 30.0, 40.0, -50.0, 400.0])
    robot.move_joints(goal)
    robot.wait_idle(10)
    np.testing.assert_allclose(robot.joints_deg(), goal, atol=1e-9)
    with pytest.raises(RobotError) as info:
        robot.move_joints(np.array([200.0, 0, 0, 0, 0, 0]))
    assert info.value.code == 1007 and robot.status().error_code == 1007


def test_velocity_mode_after_queued_move_starts_from_its_rates(make):
    robot, clock = make()
    robot.move_pose(BASE)
    robot.wait_idle(10)
    robot.set_cart_lin_vel(30.0)
    robot.move_lin([255.0, 0.0, 120.0, 0.0, 90.0, 0.0])
    clock.sleep(1.0)
    q_before = robot.joints_deg()
    qdot_before = robot.joint_vel_deg_s()
    assert np.linalg.norm(qdot_before) > 1.0
    robot.move_joints_vel(qdot_before)
    np.testing.assert_allclose(robot.joints_deg(), q_before, atol=1e-12)
    clock.sleep(0.01)
    np.testing.assert_allclose(robot.joint_vel_deg_s(), qdot_before, rtol=1e-9)


def test_move_lin_with_ik_every_substep(make):
    robot, _clock = make(move_lin_ik_period_s=0.0)
    robot.move_pose(BASE)
    robot.wait_idle(10)
    robot.set_cart_lin_vel(50.0)
    robot.move_lin([235.0, 10.0, 170.0, 0.0, 90.0, 0.0])
    robot.wait_idle(5)
    np.testing.assert_allclose(robot.pose()[:3], [235.0, 10.0, 170.0], atol=1e-9)
