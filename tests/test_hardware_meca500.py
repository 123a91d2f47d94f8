"""The mecademicpy adapter (servonet.hardware.Meca500Robot) against the protocol twin."""

from __future__ import annotations

import logging
import os
import signal
import time

import mecademicpy.robot_classes as mdc
import numpy as np
import pytest

from polling import wait_until
from servonet.devices import Robot
from servonet.errors import HardwareError, RobotError
from servonet.hardware import Meca500Config, Meca500Robot
from servonet.kinematics import MECA500, forward_kinematics, pose_to_matrix, tcp_velocity

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]  # every test here uses a heavy fixture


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
    wait_until(lambda: np.allclose(sim.joint_vel_deg_s(), qdot), 5.0, "the arm at qdot")
    q = robot.joints_deg()
    np.testing.assert_allclose(q, sim.joints_deg(), atol=0.5)
    # the reads are round trips apart while the arm moves (longer on a loaded machine), so the pose read
    # between two joint reads must match FK somewhere between them; near beta = 90 deg the Euler angles
    # amplify the gap by 1/cos(beta) (~200x), so the orientation is compared as a rotation matrix (0.01 ~ 0.6 deg)
    pose = pose_to_matrix(robot.pose())
    q_after = robot.joints_deg()
    fks = [forward_kinematics(q + s * (q_after - q), MECA500) for s in np.linspace(0.0, 1.0, 41)]
    best = min(fks, key=lambda fk: float(np.linalg.norm(fk[:3, 3] - pose[:3, 3])))
    np.testing.assert_allclose(pose[:3, 3], best[:3, 3], atol=0.05)
    np.testing.assert_allclose(pose[:3, :3], best[:3, :3], atol=0.01)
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
    _twin, make = adapter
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
    wait_until(lambda: _speed(twin) == pytest.approx(30.0), 5.0, "J1 at 30 deg/s")
    t0 = time.monotonic()
    robot.close()
    assert time.monotonic() - t0 < 1.0
    wait_until(lambda: _speed(twin) == 0.0 and twin.server.arm.paused, 0.5, "the arm halted and paused")
    robot.close()  # idempotent
    with pytest.raises(HardwareError):
        robot.joints_deg()

    with pytest.raises(RuntimeError, match=r"^inside the with block$"), make(vel_timeout_s=1.0) as robot2:
        robot2.activate_and_home()  # resumes the motion paused by the first close
        robot2.move_joints_vel(np.array([-30.0, 0, 0, 0, 0, 0]))
        wait_until(lambda: _speed(twin) == pytest.approx(30.0), 5.0, "J1 at -30 deg/s")
        raise RuntimeError("inside the with block")
    wait_until(lambda: _speed(twin) == 0.0 and twin.server.arm.paused, 0.5, "the arm halted and paused")


class _InterruptedError(Exception):
    """Raised by the Python handler the adapter chains to."""


def _python_handler(signum, frame):
    raise _InterruptedError(signum)


@pytest.fixture
def sigint_before(request):
    """Installs ``request.param`` as the SIGINT handler for one test; puts the original back after."""
    original = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, request.param)
    yield request.param
    signal.signal(signal.SIGINT, original)


@pytest.mark.parametrize(
    ("sigint_before", "raised"),
    [
        (signal.default_int_handler, KeyboardInterrupt),  # an interactive shell
        (signal.SIG_IGN, KeyboardInterrupt),  # a background job or a CI runner: still interrupts, after the halt
        (signal.SIG_DFL, KeyboardInterrupt),
        (_python_handler, _InterruptedError),  # the application's own handler runs after the halt
    ],
    indirect=["sigint_before"],
    ids=["default_int_handler", "SIG_IGN", "SIG_DFL", "python_function"],
)
def test_sigint_halts_before_the_interrupt_propagates(adapter, sigint_before, raised):
    twin, make = adapter
    robot = make(vel_timeout_s=1.0, handle_sigint=True)
    assert signal.getsignal(signal.SIGINT) == robot._on_sigint
    robot.activate_and_home()
    robot.move_joints_vel(np.array([0, 0, 0, 0, 0, 100.0]))
    wait_until(lambda: _speed(twin) == pytest.approx(100.0), 5.0, "J6 at 100 deg/s")
    with pytest.raises(raised):
        os.kill(os.getpid(), signal.SIGINT)
        wait_until(lambda: False, 5.0, "the SIGINT handler to interrupt this wait")
    # the halt was sent before the interrupt propagated; the twin applies it on its next cycle
    wait_until(lambda: _speed(twin) == 0.0 and twin.server.arm.paused, 1.0, "the arm halted and paused")
    robot.close()
    assert signal.getsignal(signal.SIGINT) is sigint_before


def test_a_sigint_handler_from_outside_python_is_left_in_place(adapter, monkeypatch, caplog):
    """``getsignal`` gives None for a handler installed by C code, which ``signal.signal`` cannot put back."""
    _twin, make = adapter
    found = signal.getsignal(signal.SIGINT)
    real_getsignal = signal.getsignal
    with monkeypatch.context() as patch, caplog.at_level(logging.WARNING, "servonet.hardware.meca500"):
        patch.setattr(signal, "getsignal", lambda s: None if s == signal.SIGINT else real_getsignal(s))
        robot = make(handle_sigint=True)
    assert real_getsignal(signal.SIGINT) is found  # not replaced
    assert "installed outside Python" in caplog.text
    robot.close()
    assert real_getsignal(signal.SIGINT) is found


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
    # the cached stream shows J6 at speed (a few cycles after the arm is), within the 0.5 s velocity timeout
    wait_until(lambda: robot.cart_vel()[3] == pytest.approx(60.0, abs=0.1), 0.4, "the cyclic wx at 60 deg/s")
    q = robot.joints_deg()
    assert abs(q[5] - twin.rig.robot.joints_deg()[5]) < 60.0 * 0.05  # at most a few cycles old
    np.testing.assert_allclose(robot.cart_vel(), tcp_velocity(q, qdot, MECA500), atol=0.5)
    robot.stop()
