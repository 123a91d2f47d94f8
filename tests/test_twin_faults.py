"""Faults over real sockets.

A servo-like client killed with kill -9 mid-motion, a dropped connection under the
hardware adapter. The arm must end up still within the velocity
timeout plus the deceleration.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from polling import holds_for, wait_until
from servonet.errors import HardwareError
from servonet.hardware import Meca500Config, Meca500Robot

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]  # every test here uses a heavy fixture

VEL_TIMEOUT_S = 0.125  # conf/robot/meca500.yaml
J1_SPEED, J1_ACCEL = 40.0, 600.0  # deg/s commanded; conf/robot/sim.yaml joint_accel_deg_s2[0]
SLACK_S = 0.1  # scheduling on a loaded 2-core machine

SERVO_CLIENT = textwrap.dedent("""
    import sys, time
    import numpy as np
    from servonet.hardware import Meca500Config, Meca500Robot
    robot = Meca500Robot(Meca500Config(address=sys.argv[1], vel_timeout_s=float(sys.argv[2])))
    robot.activate_and_home()
    n = 0
    while True:   # a 20 Hz servo loop that never ends on its own
        robot.move_joints_vel(np.array([float(sys.argv[3]), 0, 0, 0, 0, 0]))
        n += 1
        if n == 5:
            print("streaming", flush=True)
        time.sleep(0.05)
""")


def _time_to_still(robot, timeout_s: float, since: float | None = None) -> float:
    """Seconds from ``since`` (default: now, monotonic) until every joint rate is zero."""
    t0 = time.monotonic() if since is None else since
    still_at = wait_until(
        lambda: time.monotonic() if not np.any(robot.joint_vel_deg_s()) else None,
        timeout_s - (time.monotonic() - t0),
        "the arm to stand still after the fault",
        period_s=0.002,
    )
    return still_at - t0


def test_servo_client_killed_mid_motion_leaves_arm_stopped(start_twin):
    twin = start_twin()
    proc = subprocess.Popen(
        [sys.executable, "-c", SERVO_CLIENT, twin.address, str(VEL_TIMEOUT_S), str(J1_SPEED)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()  # bounded by the test timeout
        assert line.strip() == "streaming"
        wait_until(lambda: twin.rig.robot.joint_vel_deg_s()[0] == pytest.approx(J1_SPEED), 2.0, "J1 at speed")
        os.kill(proc.pid, signal.SIGKILL)
        stop_s = _time_to_still(twin.rig.robot, 2.0)
    finally:
        proc.kill()
        proc.wait(timeout=10)
    assert stop_s <= VEL_TIMEOUT_S + J1_SPEED / J1_ACCEL + SLACK_S
    q = twin.rig.robot.joints_deg()
    holds_for(lambda: np.allclose(twin.rig.robot.joints_deg(), q, atol=1e-12), 0.3, "the arm stays still")
    assert not twin.server.control_connected


def test_dropped_connection_raises_and_arm_stops(start_twin):
    twin = start_twin()
    robot = Meca500Robot(Meca500Config(address=twin.address, handle_sigint=False))
    try:
        robot.activate_and_home()
        for _ in range(6):
            robot.move_joints_vel(np.array([J1_SPEED, 0, 0, 0, 0, 0]))
            time.sleep(0.05)  # a 20 Hz servo loop's period: the stimulus, not a wait for a condition
        t0 = time.monotonic()
        twin.server.drop_connections()  # the cable is pulled
        with pytest.raises(HardwareError) as info:
            while time.monotonic() - t0 < 5.0:  # the loop keeps commanding until the client notices
                robot.move_joints_vel(np.array([J1_SPEED, 0, 0, 0, 0, 0]))
                time.sleep(0.05)
        assert type(info.value.__cause__).__name__ == "DisconnectError"
        assert _time_to_still(twin.rig.robot, 2.0, since=t0) <= VEL_TIMEOUT_S + J1_SPEED / J1_ACCEL + SLACK_S
        robot.stop()  # no link: logs instead of masking the original error
    finally:
        robot.close()
    assert twin.server.arm.paused  # the controller paused the motion when the link dropped
