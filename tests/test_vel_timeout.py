"""One velocity-timeout setting: a servo run's watchdog is control.vel_timeout_periods loop periods."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import compose_app
from servonet.control import ControlConfig, run_episode
from servonet.rig import open_rig
from servonet.sim import SimRobot

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
START = [236.0, 4.0, 52.0, 0.0, 90.0, 0.0]


class Still:
    """A predictor that never asks for motion."""

    def predict(self, image: np.ndarray) -> np.ndarray:
        return np.zeros(6)


def test_the_watchdog_follows_the_loop_period_not_a_second_setting():
    cfg = ControlConfig(dt_s=0.1, vel_timeout_periods=3.0)
    with open_rig(SIM) as rig:
        assert isinstance(rig.robot, SimRobot)
        assert rig.robot.vel_timeout_s == pytest.approx(0.05)  # the controller's default at activation
        run_episode(rig, Still(), cfg, start_pose=START, die=(238.0, 2.0, 0.0), max_steps=2)
        assert rig.robot.vel_timeout_s == pytest.approx(0.3)
        # a dead loop: one command, then silence; the arm keeps it for 3 periods of 0.1 s, not 0.125 s
        rig.robot.move_joints_vel(np.array([10.0, 0, 0, 0, 0, 0]))
        rig.clock.sleep(0.25)
        assert rig.robot.joint_vel_deg_s()[0] == pytest.approx(10.0)
        rig.clock.sleep(0.1)
        assert rig.robot.joint_vel_deg_s()[0] == pytest.approx(0.0)


def test_the_real_robot_group_holds_no_second_watchdog():
    cfg = compose_app("servo", ["policy.coarse=x", "robot=meca500"])
    assert cfg.robot.vel_timeout_s is None  # the controller's default until a servo run sets its own
    assert cfg.control.vel_timeout_periods * cfg.control.dt_s == pytest.approx(0.125)
