"""Fault rows on the hardware code path (mecademicpy adapter against the protocol twin)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from faultlib import TwinSocket

from polling import holds_for, wait_until
from servonet.hardware import Meca500Config, Meca500Robot

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]  # every test here uses a heavy fixture


def test_stale_moves_of_a_previous_client_do_not_replay_on_connect(start_twin):
    """Row 'stale queue': a client queues MovePose commands and leaves; the next adapter must not run them."""
    twin = start_twin()
    with TwinSocket(twin.server.port) as old:
        old.wait_for(3000)
        old.command("ActivateRobot", "Home", "MovePose(255,60,120,0,90,0)", "MovePose(255,-60,120,0,90,0)")
        old.wait_for(2002)
        wait_until(lambda: np.any(twin.rig.robot.joint_vel_deg_s()), 5.0, "first queued MovePose moving")
    wait_until(lambda: not twin.server.control_connected, 5.0, "the twin noticing the disconnect")
    wait_until(lambda: not np.any(twin.rig.robot.joint_vel_deg_s()), 5.0, "the arm pausing")
    q_left = twin.rig.robot.joints_deg()
    robot = Meca500Robot(Meca500Config(address=twin.address, handle_sigint=False))
    try:
        robot.activate_and_home()
        # a replayed MovePose would move the arm by many degrees within this window
        holds_for(lambda: np.allclose(twin.rig.robot.joints_deg(), q_left, atol=1e-9), 0.5, "the arm stays put")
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
        wait_until(lambda: twin.rig.robot.joint_vel_deg_s()[0] == pytest.approx(J1_SPEED), 2.0, "J1 at speed")
        os.kill(proc.pid, signal.SIGSTOP)
        stop_s = _time_to_still(twin.rig.robot, 2.0)
        assert twin.server.control_connected  # frozen, not gone: only the watchdog can stop the arm
        q = twin.rig.robot.joints_deg()
        holds_for(lambda: np.allclose(twin.rig.robot.joints_deg(), q, atol=1e-12), 0.3, "the arm stays still")
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert stop_s <= VEL_TIMEOUT_S + J1_SPEED / J1_ACCEL + SLACK_S
