"""The Meca500's own joint ranges, one source, no widening: sim robot, MuJoCo model, twin, safety supervisor."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from servonet.control import ControlConfig, ServoController
from servonet.errors import ConfigError, RobotError
from servonet.kinematics import MECA500
from servonet.rig import open_rig
from servonet.sim import WorldConfig
from servonet.sim.model import build_mjcf

SIM = {"robot": {"kind": "sim"}, "camera": {"kind": "sim"}, "world": {}, "force_sensor": {"kind": "none"}}
# Table 3.1 (Meca500 R3 firmware): J6 is the multi-turn joint (+-100 turns).
TABLE_3_1 = [[-175, 175], [-70, 90], [-135, 70], [-170, 170], [-115, 115], [-36000, 36000]]


def test_the_arm_model_is_table_3_1():
    np.testing.assert_array_equal(MECA500.joint_limits_deg, TABLE_3_1)


def test_mujoco_joint_ranges_are_the_models():
    model = mujoco.MjModel.from_xml_string(build_mjcf(WorldConfig()))
    ranges = np.array([model.joint(f"j{i}").range for i in range(1, 7)])
    np.testing.assert_allclose(np.rad2deg(ranges), TABLE_3_1, rtol=0, atol=1e-4)  # MJCF prints rad to ~1e-9


def test_sim_robot_and_supervisor_carry_the_models_ranges_and_narrowing_is_all_they_allow():
    with open_rig(SIM) as rig:
        robot = rig.robot
        np.testing.assert_array_equal(robot.joint_limits_deg, TABLE_3_1)
        with pytest.raises(RobotError, match=r"J5 .* only narrow"):
            robot.set_joint_limits(np.array(TABLE_3_1, float) * np.array([[1, 1]] * 4 + [[125 / 115] * 2] + [[1, 1]]))
        narrow = np.array(TABLE_3_1, float)
        narrow[4] = [-90.0, 90.0]
        robot.set_joint_limits(narrow)
        for _ in range(20):  # velocity mode halts before the user's range end (sim margin 0.5 deg)
            robot.move_joints_vel(np.array([0, 0, 0, 0, 300.0, 0]))
            rig.clock.sleep(0.04)
        assert 89.0 <= robot.joints_deg()[4] <= 90.0
        np.testing.assert_array_equal(robot.model_arm.joint_limits_deg, TABLE_3_1)
    safety = ServoController({"coarse": None}, ControlConfig()).safety
    np.testing.assert_array_equal(safety.arm.joint_limits_deg, TABLE_3_1)


def test_initial_joints_outside_a_range_are_refused_before_the_arm_exists():
    cfg = {**SIM, "robot": {"kind": "sim", "initial_joints_deg": [0, 0, 0, 0, 120.0, 0]}}
    msg = r"initial_joints_deg\[4\]=120 \(J5\) is outside its range \[-115, 115\]"
    with pytest.raises(ConfigError, match=msg), open_rig(cfg):
        pass
