"""Motion profiles of the simulated robot: trapezoids, joint moves, Cartesian lines.

Each motion is built when it starts (from the arm's state then) and answers
``sample(t_s) -> q_deg`` for the time since its start, plus its ``duration_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from servonet.kinematics import (
    MECA500,
    ArmModel,
    forward_kinematics,
    inverse_kinematics,
    matrix_to_pose,
    pose_to_matrix,
)

__all__ = ["Trapezoid", "JointMove", "LinearMove", "rotation_log", "rotation_exp"]


@dataclass(frozen=True)
class Trapezoid:
    """Trapezoidal (or triangular) profile of a path parameter s from 0 to 1.

    Args:
        v_max: largest ds/dt, 1/s.
        a_max: largest |d2s/dt2|, 1/s^2.
    """

    v_max: float
    a_max: float

    @property
    def _t_acc(self) -> float:
        return min(self.v_max / self.a_max, math.sqrt(1.0 / self.a_max))

    @property
    def v_peak(self) -> float:
        """Plateau (or peak) rate ds/dt, 1/s."""
        return self.a_max * self._t_acc

    @property
    def duration_s(self) -> float:
        """Total time, s."""
        t_a, v = self._t_acc, self.v_peak
        return 2.0 * t_a + max(0.0, 1.0 - v * t_a) / v

    def s(self, t_s: float) -> float:
        """Path parameter at time t (clipped to [0, 1])."""
        t_a, v, total = self._t_acc, self.v_peak, self.duration_s
        if t_s <= 0.0:
            return 0.0
        if t_s >= total:
            return 1.0
        if t_s < t_a:
            return 0.5 * self.a_max * t_s * t_s
        s_a = 0.5 * v * t_a
        if t_s <= total - t_a:
            return s_a + v * (t_s - t_a)
        dt = total - t_s
        return 1.0 - 0.5 * self.a_max * dt * dt


def _profile(distances: np.ndarray, v_limits: np.ndarray, a_limits: np.ndarray) -> Trapezoid | None:
    """Synchronized trapezoid for several axes covering ``distances`` (None if all zero)."""
    d = np.abs(np.asarray(distances, float))
    moving = d > 1e-12
    if not np.any(moving):
        return None
    return Trapezoid(
        v_max=float(np.min(v_limits[moving] / d[moving])),
        a_max=float(np.min(a_limits[moving] / d[moving])),
    )


class JointMove:
    """Joint-space interpolation q0 -> q1 (MovePose) on a synchronized trapezoid.

    Args:
        q0_deg, q1_deg: (6,) start and goal, deg.
        speed_deg_s: (6,) joint speed limits, deg/s.
        accel_deg_s2: (6,) joint accelerations, deg/s^2.
    """

    def __init__(self, q0_deg, q1_deg, speed_deg_s, accel_deg_s2):
        self.q0 = np.asarray(q0_deg, float)
        self.q1 = np.asarray(q1_deg, float)
        self.profile = _profile(self.q1 - self.q0, np.asarray(speed_deg_s), np.asarray(accel_deg_s2))

    @property
    def duration_s(self) -> float:
        """Length of the move, s (0 when there is nothing to move)."""
        return 0.0 if self.profile is None else self.profile.duration_s

    def sample(self, t_s: float, q_prev_deg: np.ndarray) -> np.ndarray:
        """Joint angles at time t since the start, deg."""
        if self.profile is None:
            return self.q1.copy()
        return self.q0 + self.profile.s(t_s) * (self.q1 - self.q0)


def rotation_log(rot: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle, rad) of a rotation matrix."""
    import mujoco

    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, float).ravel())
    vel = np.empty(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


def rotation_exp(vec: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (rad)."""
    import mujoco

    angle = float(np.linalg.norm(vec))
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    if angle > 0:
        mujoco.mju_axisAngle2Quat(quat, np.asarray(vec, float) / angle, angle)
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


class LinearMove:
    """Straight Cartesian line (MoveLin): position lerp, orientation slerp, IK per sample.

    ``sample`` is a pure function of time (IK seeded with the caller's joints),
    so the robot can evaluate the motion only when someone looks.

    Args:
        q0_deg: (6,) joints at the start, deg.
        pose1: goal TCP pose [x, y, z, alpha, beta, gamma] (mm, deg).
        lin_vel_mm_s, lin_acc_mm_s2: linear speed and acceleration of the TCP.
        ang_vel_deg_s, ang_acc_deg_s2: angular speed and acceleration.
        arm: arm model.
    """

    def __init__(
        self,
        q0_deg: ArrayLike,
        pose1: ArrayLike,
        lin_vel_mm_s: float,
        lin_acc_mm_s2: float,
        ang_vel_deg_s: float,
        ang_acc_deg_s2: float,
        arm: ArmModel = MECA500,
    ):
        self.arm = arm
        self.t0 = forward_kinematics(np.asarray(q0_deg, float), arm)
        self.t1 = pose_to_matrix(pose1)
        self.pose1 = np.asarray(pose1, float)
        self.dp = self.t1[:3, 3] - self.t0[:3, 3]
        self.rotvec = rotation_log(self.t0[:3, :3].T @ self.t1[:3, :3])
        dist = np.array([np.linalg.norm(self.dp), np.rad2deg(np.linalg.norm(self.rotvec))])
        self.profile = _profile(
            dist, np.array([lin_vel_mm_s, ang_vel_deg_s]), np.array([lin_acc_mm_s2, ang_acc_deg_s2])
        )

    @property
    def duration_s(self) -> float:
        """Length of the move, s (0 when there is nothing to move)."""
        return 0.0 if self.profile is None else self.profile.duration_s

    def target_matrix(self, t_s: float) -> np.ndarray:
        """(4, 4) TCP pose on the line at time t since the start, mm."""
        s = 1.0 if self.profile is None else self.profile.s(t_s)
        t = np.eye(4)
        t[:3, :3] = self.t0[:3, :3] @ rotation_exp(s * self.rotvec)
        t[:3, 3] = self.t0[:3, 3] + s * self.dp
        return t

    def sample(self, t_s: float, q_prev_deg: np.ndarray) -> np.ndarray:
        """Joint angles at time t, by IK seeded with the previous joints (deg).

        Raises:
            UnreachableError, JointLimitError: from the IK.
        """
        return inverse_kinematics(matrix_to_pose(self.target_matrix(t_s)), q_prev_deg, self.arm)
