"""Fault rows on the hardware code path (mecademicpy adapter against the protocol twin)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from faultlib import TwinSocket

from servonet.hardware import Meca500Config, Meca500Robot

pytestmark = pytest.mark.timeout(60)


def _wait(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"{what} not within {timeout_s} s"
        time.sleep(0.01)


def test_stale_moves_of_a_previous_client_do_not_replay_on_connect(start_twin):
    """Row 'stale queue': a client queues MovePose commands and leaves; the next adapter must not run them."""
    twin = start_twin()
    with TwinSocket(twin.server.port) as old:
        old.wait_for(3000)
        old.command("ActivateRobot", "Home", "MovePose(255,60,120,0,90,0)", "MovePose(255,-60,120,0,90,0)")
        old.wait_for(2002)
        _wait(lambda: np.any(twin.rig.robot.joint_vel_deg_s()), 5.0, "first queued MovePose moving")
    _wait(lambda: not twin.server.control_connected, 5.0, "the twin noticing the disconnect")
    _wait(lambda: not np.any(twin.rig.robot.joint_vel_deg_s()), 5.0, "the arm pausing")
    q_left = twin.rig.robot.joints_deg()
    robot = Meca500Robot(Meca500Config(address=twin.address, handle_sigint=False))
    try:
        robot.activate_and_home()
        time.sleep(0.5)  # a replayed MovePose would have moved the arm by many degrees by now
        np.testing.assert_allclose(twin.rig.robot.joints_deg(), q_left, atol=1e-9)
        assert robot.is_idle()  # and nothing is left queued
    finally:
        robot.close()


def test_a_frozen_client_sigstop_is_stopped_by_the_velocity_timeout(start_twin):
    """Row 'SIGSTOP': a servo client frozen mid-motion; the robot's watchdog stops the arm by itself."""
    from test_twin_faults import J1_ACCEL, J1_SPEED, SERVO_CLIENT, SLACK_S, VEL_TIMEOUT_S, _time_to_still

    twin = start_twin()
    proc = subprocess.Popen(
        [sys.executable, "-c", SERVO_CLIENT, twin.address, str(VEL_TIMEOUT_S), str(J1_SPEED)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "streaming"
        _wait(lambda: twin.rig.robot.joint_vel_deg_s()[0] == pytest.approx(J1_SPEED), 2.0, "J1 at speed")
        os.kill(proc.pid, signal.SIGSTOP)
        stop_s = _time_to_still(twin.rig.robot, 2.0)
        assert twin.server.control_connected  # frozen, not gone: only the watchdog can stop the arm
        q = twin.rig.robot.joints_deg()
        time.sleep(0.3)
        np.testing.assert_allclose(twin.rig.robot.joints_deg(), q, atol=1e-12)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert stop_s <= VEL_TIMEOUT_S + J1_SPEED / J1_ACCEL + SLACK_S
