"""``servonet-twin port=PORT`` in its own process.

The unmodified mecademicpy client moves J1 with MoveJointsVel for 1 s, and the arm
stops once commands stop.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mecademicpy.robot as mdr
import numpy as np
import pytest

from polling import holds_for, wait_until

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]

J1_SPEED = 20.0  # deg/s


def test_servonet_twin_acceptance(tmp_path, free_port):
    port = free_port()
    proc = subprocess.Popen(
        [
            str(Path(sys.executable).with_name("servonet-twin")),
            f"port={port}",
            "mjpeg_port=null",
            f"hydra.run.dir={tmp_path}/hydra",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
    )
    robot = mdr.Robot()
    try:
        line = ""
        while not line.startswith("servonet-twin ready:") and proc.poll() is None:
            line = proc.stdout.readline()  # bounded by the test timeout
        assert line.startswith(f"servonet-twin ready: control 127.0.0.1:{port}"), line
        robot.Connect(f"127.0.0.1:{port}", disconnect_on_exception=False, timeout=5)
        robot.ActivateAndHome()
        robot.WaitHomed(timeout=10)
        robot.SetVelTimeout(0.1)
        q0 = robot.GetRtJointPos(timeout=2)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 1.0:
            robot.MoveJointsVel(J1_SPEED, 0, 0, 0, 0, 0)
            time.sleep(0.05)  # the client's command period: the stimulus, not a wait for a condition
        moving = robot.GetRtCartVel(timeout=2)
        # stops by itself: 0.1 s timeout + 20/600 s deceleration, well within 0.5 s
        wait_until(lambda: np.allclose(robot.GetRtCartVel(timeout=2), 0.0, atol=1e-9), 0.5, "the arm to stop by itself")
        q1 = robot.GetRtJointPos(timeout=2)
        holds_for(lambda: np.allclose(robot.GetRtJointPos(timeout=2), q1, atol=1e-9), 0.3, "the arm stays stopped")
        still = robot.GetRtCartVel(timeout=2)
        robot.Disconnect()
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=30)
    assert np.linalg.norm(moving[:3]) > 1.0  # it was moving while commanded
    assert q1[0] - q0[0] == pytest.approx(J1_SPEED * 1.1, abs=J1_SPEED * 0.15)  # ~1 s + timeout + decel
    np.testing.assert_allclose(q1[1:], q0[1:], atol=1e-9)
    np.testing.assert_allclose(still, 0.0, atol=1e-9)
    assert proc.returncode == 0, out
