"""Rotations and poses in Mecademic's convention.

Poses are ``[x, y, z, alpha, beta, gamma]`` in mm and deg with Mecademic's
mobile XYZ Euler angles, ``R = Rx(alpha) Ry(beta) Rz(gamma)``. Yaw is a turn about the
base's vertical (z) axis, the one rotation the grid scans and the servo loop use beside the
working orientation (issue 12): :func:`yawed_pose`, :func:`yaw_deg`, :func:`fold_yaw_deg`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from servonet.errors import KinematicsError

__all__ = [
    "euler_xyz_to_matrix",
    "fold_yaw_deg",
    "matrix_to_euler_xyz",
    "matrix_to_pose",
    "pose_to_matrix",
    "rotation_from_vector_deg",
    "rotation_vector_deg",
    "slerp_rotation",
    "yaw_deg",
    "yawed_pose",
]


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


def rotation_vector_deg(rot: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 3) rotation vectors (axis * angle), deg; angles below 180°."""
    r = np.asarray(rot, dtype=float)
    vee = 0.5 * np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1)
    sin = np.linalg.norm(vee, axis=-1, keepdims=True)
    cos = (np.trace(r, axis1=-2, axis2=-1)[..., None] - 1.0) / 2.0
    angle = np.arctan2(sin, np.clip(cos, -1.0, 1.0))
    ratio = np.where(sin > 1e-12, angle / np.where(sin > 1e-12, sin, 1.0), 1.0)  # angle/sin -> 1 at 0
    return np.rad2deg(vee * ratio)


def rotation_from_vector_deg(vec_deg: ArrayLike) -> np.ndarray:
    """(3,) rotation vector (axis * angle, deg) -> (3, 3) rotation matrix (Rodrigues)."""
    v = np.deg2rad(np.asarray(vec_deg, dtype=float))
    angle = float(np.linalg.norm(v))
    if angle < 1e-15:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


def slerp_rotation(rot0: np.ndarray, rot1: np.ndarray, s: float) -> np.ndarray:
    """(3, 3) rotation a fraction ``s`` in [0, 1] of the way from ``rot0`` to ``rot1`` (the MoveLin's path)."""
    r0 = np.asarray(rot0, dtype=float)
    return r0 @ rotation_from_vector_deg(s * rotation_vector_deg(r0.T @ np.asarray(rot1, dtype=float)))


def yawed_pose(pose: ArrayLike, yaw: float) -> np.ndarray:
    """(6,) ``pose`` (mm, deg) turned by ``yaw`` deg about the base's vertical axis, position kept.

    The orientation becomes ``Rz(yaw) @ R(pose)``; ``yaw = 0`` returns the pose unchanged (bit for bit).
    """
    p = np.asarray(pose, dtype=float)
    if yaw == 0.0:
        return p.copy()
    rot = _rot_z(np.deg2rad(float(yaw))) @ euler_xyz_to_matrix(p[3:])
    return np.concatenate([p[:3], matrix_to_euler_xyz(rot)])


def yaw_deg(rot: np.ndarray, rot_ref: np.ndarray) -> float:
    """Yaw of ``rot`` from ``rot_ref`` about the base's vertical axis, deg in (-180, 180].

    The heading of ``rot @ rot_ref.T`` (where it turns the base x axis): exact for a pure turn
    about z, the turn of the horizontal plane for a slightly tilted one.
    """
    m = np.asarray(rot, dtype=float) @ np.asarray(rot_ref, dtype=float).T
    return float(np.rad2deg(np.arctan2(m[1, 0], m[0, 0])))


def fold_yaw_deg(yaw: ArrayLike, period_deg: float = 90.0) -> np.ndarray:
    """Yaw folded into ``[-period/2, period/2)`` deg: the equivalent of a ``period``-symmetric shape (a die: 90).

    Returns:
        Same shape as ``yaw``, deg.
    """
    y = np.asarray(yaw, dtype=float)
    half = period_deg / 2.0
    return np.mod(y + half, period_deg) - half
