"""Rotations and poses in Mecademic's convention.

Poses are ``[x, y, z, alpha, beta, gamma]`` in mm and deg with Mecademic's
mobile XYZ Euler angles, ``R = Rx(alpha) Ry(beta) Rz(gamma)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from servonet.errors import KinematicsError

__all__ = ["euler_xyz_to_matrix", "matrix_to_euler_xyz", "matrix_to_pose", "pose_to_matrix"]


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_xyz_to_matrix(euler_deg: ArrayLike) -> np.ndarray:
    """Mecademic mobile XYZ Euler angles to a rotation matrix.

    Args:
        euler_deg: (3,) ``[alpha, beta, gamma]``, deg.

    Returns:
        (3, 3) ``Rx(alpha) @ Ry(beta) @ Rz(gamma)``.
    """
    a, b, g = np.deg2rad(np.asarray(euler_deg, dtype=float))
    return _rot_x(a) @ _rot_y(b) @ _rot_z(g)


_GIMBAL_EPS = 1e-9


def matrix_to_euler_xyz(rot: np.ndarray) -> np.ndarray:
    """Rotation matrix to Mecademic mobile XYZ Euler angles.

    beta lies in [-90, 90] deg. At gimbal lock (beta = +-90 deg, the working
    orientation [0, 90, 0] of this project) only alpha +- gamma is defined;
    alpha is then reported as 0 and gamma carries the whole rotation.

    Returns:
        (3,) ``[alpha, beta, gamma]``, deg, alpha and gamma in (-180, 180].
    """
    r = np.asarray(rot, dtype=float)
    sb = float(np.clip(r[0, 2], -1.0, 1.0))
    cb = float(np.hypot(r[0, 0], r[0, 1]))
    beta = np.arctan2(sb, cb)
    if cb > _GIMBAL_EPS:
        alpha = np.arctan2(-r[1, 2], r[2, 2])
        gamma = np.arctan2(-r[0, 1], r[0, 0])
    else:
        # R = Rx(a) Ry(+-90) Rz(g): the lower-left block depends on a +- g only.
        alpha = 0.0
        gamma = np.arctan2(r[1, 0], r[1, 1])
    return np.rad2deg(np.array([alpha, beta, gamma]))


def pose_to_matrix(pose: ArrayLike) -> np.ndarray:
    """``[x, y, z, alpha, beta, gamma]`` (mm, deg) to a (4, 4) transform (mm)."""
    p = np.asarray(pose, dtype=float)
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise KinematicsError(f"pose must be 6 finite numbers [x,y,z,a,b,g], got {pose!r}")
    t = np.eye(4)
    t[:3, :3] = euler_xyz_to_matrix(p[3:])
    t[:3, 3] = p[:3]
    return t


def matrix_to_pose(transform: np.ndarray) -> np.ndarray:
    """(4, 4) transform (mm) to ``[x, y, z, alpha, beta, gamma]`` (mm, deg)."""
    t = np.asarray(transform, dtype=float)
    return np.concatenate([t[:3, 3], matrix_to_euler_xyz(t[:3, :3])])
