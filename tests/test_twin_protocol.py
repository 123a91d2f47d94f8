"""The protocol twin over real loopback sockets.

Driven by the unmodified mecademicpy client (and a raw socket where the exact message
order is the point).
"""

from __future__ import annotations

import socket
import time

import mecademicpy._robot_base as mdr_base
import mecademicpy.robot as mdr
import numpy as np
import pytest

from polling import holds_for, wait_until
from servonet.kinematics import MECA500, forward_kinematics, matrix_to_pose, tcp_velocity

pytestmark = [pytest.mark.slow, pytest.mark.timeout(60)]  # every test here uses a heavy fixture

J1_ACCEL = 600.0  # conf/robot/sim.yaml joint_accel_deg_s2[0], deg/s^2


@pytest.fixture
def connect():
    """``connect(twin) -> mecademicpy Robot`` (asynchronous mode, no auto-disconnect)."""
    robots = []

    def _connect(twin):
        robot = mdr.Robot()
        robot.Connect(twin.address, disconnect_on_exception=False, timeout=3)
        robots.append(robot)
        return robot

    yield _connect
    for robot in robots:
        robot.Disconnect()


def _activate(robot) -> None:
    robot.ActivateAndHome()
    robot.WaitActivated(timeout=5)
    robot.WaitHomed(timeout=5)


def _wait_still(twin, timeout_s: float) -> float:
    """Polls the simulated joint rates (every 2 ms) until all are zero; returns when (monotonic s)."""
    return wait_until(
        lambda: time.monotonic() if not np.any(twin.rig.robot.joint_vel_deg_s()) else None,
        timeout_s,
        "the arm to stand still",
        period_s=0.002,
    )


def _moving(twin) -> bool:
    return bool(np.any(twin.rig.robot.joint_vel_deg_s()))


def _cruising(twin, span_s: float = 0.02):
    """A condition for wait_until: the joint rates, once non-zero and unchanged over ``span_s``.

    ``span_s`` is simulated time: unchanged rates over it mean the acceleration is over.
    """
    last: list = []

    def check():
        t, qdot = twin.rig.clock.now(), twin.rig.robot.joint_vel_deg_s()
        if not last or not np.array_equal(qdot, last[1]):
            last[:] = [t, qdot]
            return None
        return qdot if np.any(qdot) and t - last[0] >= span_s else None

    return check


@pytest.mark.parametrize("firmware", ["8.4.4", "9.3.0", "10.2.1"])
def test_connect_activate_home_each_firmware(start_twin, connect, monkeypatch, free_port, firmware):
    overrides = [f"firmware_version={firmware}"]
    if firmware.startswith("8."):
        # mecademicpy hard-codes the monitoring port (10001); a free one keeps parallel runs apart.
        monitor = free_port()
        monkeypatch.setattr(mdr_base, "MX_ROBOT_TCP_PORT_FEED", monitor)
        overrides.append(f"monitor_port={monitor}")
    twin = start_twin(*overrides)
    robot = connect(twin)
    info = robot.GetRobotInfo()
    assert str(info.version).startswith(firmware)
    assert info.serial == "M500-TWIN-0001"
    expected_monitors = 1 if firmware.startswith("8.") else 0
    # the client opens its monitoring socket asynchronously
    wait_until(lambda: twin.server.monitoring_clients == expected_monitors, 2.0, "the monitoring connection")
    _activate(robot)
    status = robot.GetStatusRobot(synchronous_update=True, timeout=2)
    assert status.activation_state and status.homing_state and not status.error_status
    target = [10.0, -5.0, 5.0, 0.0, 30.0, 20.0]
    robot.MoveJoints(*target)
    robot.WaitIdle(timeout=10)
    q_sim = twin.rig.robot.joints_deg()
    np.testing.assert_allclose(q_sim, target, atol=1e-9)
    np.testing.assert_allclose(robot.GetRtJointPos(timeout=2), q_sim, atol=1e-5)
    np.testing.assert_allclose(
        robot.GetRtCartPos(timeout=2), matrix_to_pose(forward_kinematics(q_sim, MECA500)), atol=1e-4
    )
    # the cyclic stream arrives on its own (control port >= 9, monitoring port 8.4.x)
    robot.WaitEndOfCycle(timeout=2)
    cached = robot.GetRtJointPos(synchronous_update=False, include_timestamp=True)
    assert cached.timestamp > 0


@pytest.mark.parametrize("timeout_s", [0.05, 0.3])
def test_velocity_timeout_stops_the_arm(start_twin, connect, timeout_s):
    twin = start_twin()
    robot = connect(twin)
    _activate(robot)
    robot.SetVelTimeout(timeout_s)
    speed, accel = 30.0, J1_ACCEL
    q0 = robot.GetRtJointPos(timeout=2)[0]
    t_start = time.monotonic()
    while time.monotonic() - t_start < 0.5:
        robot.MoveJointsVel(speed, 0, 0, 0, 0, 0)
        t_last = time.monotonic()
        time.sleep(0.02)  # the client's command period: the stimulus, not a wait for a condition
    t_stop = _wait_still(twin, 3.0)
    coast_s = t_stop - t_last
    # decelerates only after the timeout, and then within the joint's deceleration
    assert coast_s >= timeout_s - 0.02
    assert coast_s <= timeout_s + speed / accel + 0.1
    moved = robot.GetRtJointPos(timeout=2)[0] - q0
    expected = speed * (t_last - t_start) + speed * timeout_s + speed**2 / (2 * accel)
    assert moved == pytest.approx(expected, abs=speed * 0.08)


def test_joint_vel_limit_scales_speed_and_cart_vel_matches_kinematics(start_twin, connect):
    twin = start_twin()
    robot = connect(twin)
    _activate(robot)
    robot.SetJointVelLimit(50)
    robot.SetVelTimeout(0.5)
    robot.MoveJointsVel(0, 0, 0, 0, 0, 500)  # J6 nominal 500 deg/s -> 250 at 50 %
    cruise = wait_until(_cruising(twin), 0.45, "J6 done accelerating")  # within the 0.5 s velocity timeout
    np.testing.assert_allclose(cruise[5], 250.0, rtol=1e-6)
    qdot = np.array([20, -10, 10, 0, 15, 0.0])
    robot.MoveJointsVel(*qdot)
    np.testing.assert_allclose(wait_until(_cruising(twin), 0.45, "the arm done accelerating"), qdot, rtol=1e-6)
    q, v = robot.GetRtJointPos(timeout=2), robot.GetRtCartVel(timeout=2)
    np.testing.assert_allclose(v, tcp_velocity(np.array(q), np.array([20, -10, 10, 0, 15, 0.0]), MECA500), atol=0.5)
    robot.MoveJointsVel(0, 0, 0, 0, 0, 0)


def test_checkpoint_fires_between_queued_moves(start_twin, connect):
    twin = start_twin()
    robot = connect(twin)
    _activate(robot)
    a = np.array([255.0, 40.0, 190.0, 0.0, 90.0, 0.0])
    b = np.array([255.0, -40.0, 150.0, 0.0, 90.0, 0.0])
    robot.MovePose(*a)
    checkpoint = robot.SetCheckpoint(1)
    robot.MovePose(*b)
    checkpoint.wait(timeout=10)
    at_checkpoint = np.array(robot.GetRtCartPos(timeout=2))
    assert np.linalg.norm(at_checkpoint[:3] - a[:3]) < 2.0
    robot.WaitIdle(timeout=10)
    np.testing.assert_allclose(robot.GetRtCartPos(timeout=2), b, atol=1e-3)


class RawClient:
    """A bare TCP client: send commands, read ``(code, data)`` messages."""

    def __init__(self, port: int):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.buf = b""

    def send(self, *commands: str) -> None:
        self.sock.sendall(b"".join(c.encode() + b"\0" for c in commands))

    def read_until(self, predicate, timeout_s: float = 10.0) -> list[tuple[int, str]]:
        got: list[tuple[int, str]] = []
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            while b"\0" in self.buf:
                raw, self.buf = self.buf.split(b"\0", 1)
                code, data = raw.decode()[1:-1].split("][", 1)
                got.append((int(code), data))
                if predicate(got):
                    return got
            self.sock.settimeout(max(0.01, deadline - time.monotonic()))
            self.buf += self.sock.recv(4096)
        raise AssertionError(f"condition not met within {timeout_s} s; got {got}")

    def close(self) -> None:
        self.sock.close()


def _status(data: str) -> list[int]:
    return [int(x) for x in data.split(",")]


def test_raw_order_checkpoint_before_end_of_block_and_error_codes(start_twin):
    twin = start_twin()
    c = RawClient(twin.server.port)
    try:
        hello = c.read_until(lambda g: g[-1][0] == 3000)
        assert hello[-1] == (3000, "Connected to Meca500 R3 v9.3.0")
        c.send("MovePose(255,0,190,0,90,0)")
        assert c.read_until(lambda g: g[-1][0] == 1005)[-1][0] == 1005  # not activated
        c.send("ActivateRobot", "Home", "SyncCmdQueue(42)")
        got = c.read_until(lambda g: g[-1] == (2097, "42"))
        assert [m[0] for m in got if m[0] in (2000, 2002)] == [2000, 2002]
        c.send("MovePose(255,0,190,0,90,0)", "SetCheckpoint(7)")
        got = c.read_until(
            lambda g: g[-1][0] == 2007 and _status(g[-1][1])[5] == 1 and any(m == (3030, "7") for m in g)
        )
        statuses = [i for i, m in enumerate(got) if m[0] == 2007]
        busy = [i for i in statuses if _status(got[i][1])[5] == 0]
        assert busy, "an end-of-block=0 status must be pushed while moving"
        assert busy[0] < got.index((3030, "7")) < statuses[-1]
        # error state: 1016, commands refused with 1011, ResetError 2005 / 2006
        c.send("MovePose(900,0,190,0,90,0)")
        got = c.read_until(lambda g: g[-1][0] == 2007 and _status(g[-1][1])[3] == 1)
        assert any(m[0] == 1016 for m in got)
        c.send("MoveJointsVel(10,0,0,0,0,0)")
        assert c.read_until(lambda g: g[-1][0] == 1011)
        c.send("ResetError")
        got = c.read_until(lambda g: g[-1][0] == 2007 and _status(g[-1][1])[3] == 0)
        assert any(m[0] == 2005 for m in got)
        c.send("ResetError")
        assert c.read_until(lambda g: g[-1][0] == 2006)
        second = RawClient(twin.server.port)
        assert second.read_until(lambda g: g[-1][0] == 3001)  # one control client at a time
        second.close()
    finally:
        c.close()


def test_pause_resume_and_clear_motion(start_twin, connect):
    twin = start_twin()
    robot = connect(twin)
    _activate(robot)
    target = np.array([210.0, 60.0, 120.0, 0.0, 90.0, 0.0])
    robot.MovePose(*target)
    wait_until(lambda: _moving(twin), 2.0, "the MovePose to start")
    robot.PauseMotion()
    robot.WaitMotionPaused(timeout=2)
    _wait_still(twin, 1.0)
    held = np.array(robot.GetRtCartPos(timeout=2))
    holds_for(lambda: np.allclose(robot.GetRtCartPos(timeout=2), held, atol=1e-9), 0.2, "the paused arm stays put")
    assert np.linalg.norm(held[:3] - target[:3]) > 5.0
    robot.ResumeMotion()
    robot.WaitMotionResumed(timeout=2)
    robot.WaitIdle(timeout=10)
    np.testing.assert_allclose(robot.GetRtCartPos(timeout=2), target, atol=1e-3)
    robot.MovePose(255.0, 0.0, 190.0, 0.0, 90.0, 0.0)
    wait_until(lambda: _moving(twin), 2.0, "the MovePose to start")
    robot.ClearMotion()
    robot.WaitMotionCleared(timeout=2)
    _wait_still(twin, 1.0)
    cleared_at = np.array(robot.GetRtCartPos(timeout=2))
    robot.ResumeMotion()
    robot.WaitMotionResumed(timeout=2)
    holds_for(  # the queue was dropped: nothing left to resume
        lambda: np.allclose(robot.GetRtCartPos(timeout=2), cleared_at, atol=1e-9), 0.2, "the cleared arm stays put"
    )


def test_set_cart_lin_vel_sets_the_movelin_speed(start_twin, connect):
    twin = start_twin()
    robot = connect(twin)
    _activate(robot)
    robot.MovePose(255.0, -15.0, 190.0, 0.0, 90.0, 0.0)
    robot.WaitIdle(timeout=10)
    robot.SetCartLinVel(20.0)
    robot.MoveLin(255.0, 15.0, 190.0, 0.0, 90.0, 0.0)  # 30 mm: 1.5 s at 20 mm/s

    def cruising():
        v = np.array(robot.GetRtCartVel(timeout=2))
        return v if abs(v[1] - 20.0) < 0.5 else None

    v = wait_until(cruising, 1.0, "the MoveLin at its cruise speed")  # well before the line's end
    np.testing.assert_allclose(v[:3], [0.0, 20.0, 0.0], atol=0.5)
    robot.WaitIdle(timeout=10)
    np.testing.assert_allclose(robot.GetRtCartPos(timeout=2)[:3], [255.0, 15.0, 190.0], atol=1e-3)


def test_set_joint_limits_only_narrows_and_takes_effect_when_enabled(start_twin):
    twin = start_twin()
    robot = twin.rig.robot
    c = RawClient(twin.server.port)
    try:
        c.read_until(lambda g: g[-1][0] == 3000)
        c.send("GetJointLimits(5)")
        assert c.read_until(lambda g: g[-1][0] == 2090)[-1] == (2090, "5,-115.000000,115.000000")
        c.send("SetJointLimits(5,-125,125)")  # wider than the Meca500's own J5: refused, nothing changes
        assert "only narrow" in c.read_until(lambda g: g[-1][0] == 1003)[-1][1]
        c.send("SetJointLimits(5,-100,100)", "GetJointLimits(5)", "GetJointLimits(-5)")
        got = c.read_until(lambda g: sum(m[0] == 2090 for m in g) == 2)
        assert [m for m in got if m[0] == 2090] == [
            (2090, "5,-115.000000,115.000000"),
            (2090, "5,-100.000000,100.000000"),
        ]
        np.testing.assert_array_equal(robot.joint_limits_deg[4], [-115.0, 115.0])  # not enabled yet
        c.send("SetJointLimitsCfg(1)")
        c.read_until(lambda g: g[-1][0] == 2093)
        np.testing.assert_array_equal(robot.joint_limits_deg[4], [-100.0, 100.0])
        np.testing.assert_array_equal(robot.model_arm.joint_limits_deg, MECA500.joint_limits_deg)
        c.send("ActivateRobot", "Home", "SetJointLimits(5,-110,110)")
        assert c.read_until(lambda g: g[-1][0] == 1026)  # only while deactivated
        c.send("MoveJoints(0,0,0,0,105,0)")  # inside the Meca500's range, outside the user's
        got = c.read_until(lambda g: g[-1][0] == 2007 and _status(g[-1][1])[3] == 1)
        assert any(m[0] == 1007 for m in got)
        assert abs(robot.joints_deg()[4]) <= 100.0
    finally:
        c.close()
