"""The mecademicpy adapter (servonet.hardware.Meca500Robot) against the protocol twin."""

from __future__ import annotations

import os
import signal
import time

import mecademicpy.robot_classes as mdc
import numpy as np
import pytest

from servonet.devices import Robot
from servonet.errors import HardwareError, RobotError
from servonet.hardware import Meca500Config, Meca500Robot
from servonet.kinematics import MECA500, forward_kinematics, matrix_to_pose, tcp_velocity

pytestmark = pytest.mark.timeout(60)


@pytest.fixture
def adapter(start_twin):
    """``(twin, make(**cfg) -> Meca500Robot)``; adapters are closed at teardown."""
    twin = start_twin()
    made = []

    def make(**overrides):
        robot = Meca500Robot(Meca500Config(address=twin.address, **{"handle_sigint": False, **overrides}))
        made.append(robot)
        return robot

    yield twin, make
    for robot in made:
        robot.close()


def _speed(twin) -> float:
    return float(np.max(np.abs(twin.rig.robot.joint_vel_deg_s())))


def test_activation_applies_settings_and_reads_match_the_arm(adapter):
    twin, make = adapter
    robot = make(vel_timeout_s=0.15, joint_vel_limit_percent=50.0)
    assert isinstance(robot, Robot)
    robot.activate_and_home()
    sim = twin.rig.robot
    assert sim.vel_timeout_s == pytest.approx(0.15)
    np.testing.assert_allclose(sim.joint_speed_limits_deg_s, 0.5 * MECA500.joint_speed_limits_deg_s)
    robot.move_pose(np.array([255.0, 30.0, 170.0, 0.0, 90.0, 0.0]))
    assert not robot.is_idle()  # the status round trip sees the queued move at once
    robot.wait_idle(10.0)
    assert robot.is_idle()
    np.testing.assert_allclose(robot.pose(), [255.0, 30.0, 170.0, 0.0, 90.0, 0.0], atol=1e-3)
    qdot = np.array([10.0, -5.0, 5.0, 0.0, 8.0, 0.0])
    robot.move_joints_vel(qdot)
    time.sleep(0.1)
    q = robot.joints_deg()
    np.testing.assert_allclose(q, sim.joints_deg(), atol=0.5)
    np.testing.assert_allclose(robot.pose(), matrix_to_pose(forward_kinematics(q, MECA500)), atol=0.5)
    np.testing.assert_allclose(robot.cart_vel(), tcp_velocity(q, qdot, MECA500), atol=0.5)
    robot.stop()
    assert _speed(twin) == 0.0
    robot.move_lin(np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0]))  # stop() leaves it usable
    robot.wait_idle(10.0)
    np.testing.assert_allclose(robot.pose()[:3], [255.0, 0.0, 190.0], atol=1e-3)
    robot.move_joints(np.array([10.0, -5.0, 5.0, 0.0, 30.0, 0.0]))
    robot.wait_idle(10.0)
    np.testing.assert_allclose(robot.joints_deg(), [10.0, -5.0, 5.0, 0.0, 30.0, 0.0], atol=1e-5)


def test_error_states_surface_with_meca500_codes(adapter):
    twin, make = adapter
    robot = make()
    robot.activate_and_home()
    robot.move_pose(np.array([900.0, 0.0, 190.0, 0.0, 90.0, 0.0]))
    with pytest.raises(RobotError) as out_of_reach:
        robot.wait_idle(5.0)
    assert out_of_reach.value.code == 1016
    assert isinstance(out_of_reach.value.__cause__, mdc.MecademicException)
    with pytest.raises(RobotError) as refused:
        robot.move_joints_vel(np.zeros(6))
    assert refused.value.code == 1016  # the cause, not the 1011 "already in error" replies
    robot.reset_error()
    robot.move_joints(np.array([0.0, 0.0, 0.0, 0.0, 200.0, 0.0]))  # J5 range is +-115 deg
    with pytest.raises(RobotError) as over_limit:
        robot.wait_idle(5.0)
    assert over_limit.value.code == 1007
    robot.reset_error()
    robot.move_pose(np.array([255.0, 0.0, 190.0, 0.0, 90.0, 0.0]))
    robot.wait_idle(10.0)
    assert robot.is_idle() and not robot.in_error()


def test_close_and_context_exit_halt_the_arm_at_once(adapter):
    twin, make = adapter
    robot = make(vel_timeout_s=1.0)  # without close() the arm would coast for 1 s
    robot.activate_and_home()
    robot.move_joints_vel(np.array([30.0, 0, 0, 0, 0, 0]))
    time.sleep(0.2)
    assert _speed(twin) == pytest.approx(30.0)
    t0 = time.monotonic()
    robot.close()
    assert time.monotonic() - t0 < 1.0
    time.sleep(0.1)
    assert _speed(twin) == 0.0 and twin.server.arm.paused
    robot.close()  # idempotent
    with pytest.raises(HardwareError):
        robot.joints_deg()

    with pytest.raises(ZeroDivisionError):
        with make(vel_timeout_s=1.0) as robot2:
            robot2.activate_and_home()  # resumes the motion paused by the first close
            robot2.move_joints_vel(np.array([-30.0, 0, 0, 0, 0, 0]))
            time.sleep(0.2)
            1 / 0
    time.sleep(0.1)
    assert _speed(twin) == 0.0 and twin.server.arm.paused


def test_sigint_halts_before_the_interrupt_propagates(adapter):
    twin, make = adapter
    robot = make(vel_timeout_s=1.0, handle_sigint=True)
    robot.activate_and_home()
    robot.move_joints_vel(np.array([0, 0, 0, 0, 0, 100.0]))
    time.sleep(0.2)
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2.0)  # interrupted long before
    time.sleep(0.1)
    assert _speed(twin) == 0.0 and twin.server.arm.paused
    robot.close()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_bad_inputs_and_timeouts_are_hardware_errors(adapter, start_twin):
    twin, make = adapter
    robot = make()
    robot.activate_and_home()
    with pytest.raises(HardwareError, match="NaN"):
        robot.move_joints_vel(np.array([np.nan, 0, 0, 0, 0, 0]))
    assert _speed(twin) == 0.0  # nothing was sent
    robot.move_pose(np.array([210.0, 60.0, 120.0, 0.0, 90.0, 0.0]))
    with pytest.raises(HardwareError, match="in time") as late:
        robot.wait_idle(0.05)
    assert isinstance(late.value.__cause__, mdc.TimeoutException)
    with pytest.raises(HardwareError, match="cannot connect") as refused:
        Meca500Robot(Meca500Config(address="127.0.0.1:1", connect_timeout_s=0.5, handle_sigint=False))
    assert isinstance(refused.value.__cause__, mdc.MecademicException)


def test_cached_reads_follow_the_cyclic_stream(adapter):
    twin, make = adapter
    robot = make(synchronous_reads=False, vel_timeout_s=0.5)
    robot.activate_and_home()
    qdot = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 60.0])
    robot.move_joints_vel(qdot)
    time.sleep(0.3)  # past the 0.1 s acceleration, within the velocity timeout
    q = robot.joints_deg()
    assert abs(q[5] - twin.rig.robot.joints_deg()[5]) < 60.0 * 0.05  # at most a few cycles old
    np.testing.assert_allclose(robot.cart_vel(), tcp_velocity(q, qdot, MECA500), atol=0.5)
    robot.stop()
