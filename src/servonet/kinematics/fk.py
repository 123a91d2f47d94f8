"""Forward kinematics of a DH chain.

DH link transforms, the frames of the chain, the TCP pose, the geometric
Jacobian (thesis eq. 4.9) and the TCP velocity.

Joint angles in deg are turned into DH angles in rad by
:func:`~servonet.kinematics.arm.theta_rad` only; lengths stay in mm. The
geometric Jacobian maps joint rates in rad/s to ``[linear mm/s; angular rad/s]``
in the base frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from servonet.kinematics.arm import MECA500, ArmModel, theta_rad

__all__ = ["chain_frames", "dh_transform", "forward_kinematics", "geometric_jacobian", "link_frames", "tcp_velocity"]


def dh_transform(a_mm: ArrayLike, alpha_rad: ArrayLike, d_mm: ArrayLike, theta_rad: ArrayLike) -> np.ndarray:
    """Homogeneous transform of one DH link (thesis eq. 2.10), or of many at once.

    The four link parameters are scalars or arrays broadcasting to one shape ``S``.

    Args:
        a_mm: link length a, mm.
        alpha_rad: link twist alpha, rad.
        d_mm: link offset d, mm.
        theta_rad: joint angle theta (DH offset included), rad.

    Returns:
        (*S, 4, 4) transform(s) from frame i to frame i-1, translation in mm.
    """
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    t = np.zeros((*np.broadcast(a_mm, alpha_rad, d_mm, theta_rad).shape, 4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 2], t[..., 0, 3] = ct, -st * ca, st * sa, a_mm * ct
    t[..., 1, 0], t[..., 1, 1], t[..., 1, 2], t[..., 1, 3] = st, ct * ca, -ct * sa, a_mm * st
    t[..., 2, 1], t[..., 2, 2], t[..., 2, 3] = sa, ca, d_mm
    t[..., 3, 3] = 1.0
    return t


def link_frames(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """Cumulative frames ``T_0^0 ... T_6^0`` of the chain.

    Args:
        q_deg: (6,) joint angles, deg.
        arm: the arm model.

    Returns:
        (7, 4, 4) transforms of frames 0..6 in the base frame, mm.
    """
    return chain_frames(theta_rad(q_deg, arm), arm)


def chain_frames(theta_rad: np.ndarray, arm: ArmModel) -> np.ndarray:
    """Cumulative frames of the first links of the chain, for one or many joint vectors.

    Args:
        theta_rad: (..., n) DH joint angles (offsets included) of links 1..n, rad.
        arm: the arm model.

    Returns:
        (..., n + 1, 4, 4) frames ``T_0^0 ... T_n^0`` in the base frame, mm.
    """
    n = theta_rad.shape[-1]
    dh = arm.dh[:n]
    links = dh_transform(dh[:, 0], np.deg2rad(dh[:, 1]), dh[:, 2], theta_rad)
    frames = np.empty((*links.shape[:-3], n + 1, 4, 4))
    frames[..., 0, :, :] = np.eye(4)
    for i in range(n):
        frames[..., i + 1, :, :] = frames[..., i, :, :] @ links[..., i, :, :]
    return frames


def forward_kinematics(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """TCP pose in the base frame.

    Args:
        q_deg: (6,) joint angles, deg.
        arm: the arm model (default: with the gripper tool row).

    Returns:
        (4, 4) homogeneous transform, translation in mm.
    """
    return link_frames(q_deg, arm)[6]


def geometric_jacobian(q_deg: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """Geometric Jacobian of the TCP in the base frame (thesis eq. 4.9).

    Args:
        q_deg: (6,) joint angles, deg.
        arm: the arm model.

    Returns:
        (6, 6) matrix mapping joint rates in rad/s to the twist
        ``[v_x, v_y, v_z (mm/s), w_x, w_y, w_z (rad/s)]``.
    """
    frames = link_frames(q_deg, arm)
    z = frames[:6, :3, 2]  # (6, 3) joint axes z_{i-1}
    arms = frames[6, :3, 3] - frames[:6, :3, 3]  # (6, 3) from each joint's origin to the TCP, mm
    return np.vstack([np.cross(z, arms).T, z.T])


def tcp_velocity(q_deg: np.ndarray, qdot_deg_s: np.ndarray, arm: ArmModel = MECA500) -> np.ndarray:
    """TCP velocity as the Meca500's GetRtCartVel reports it.

    Args:
        q_deg: (6,) joint angles, deg.
        qdot_deg_s: (6,) joint rates, deg/s.
        arm: the arm model.

    Returns:
        (6,) ``[v_x, v_y, v_z (mm/s), w_x, w_y, w_z (deg/s)]`` in the base frame.
    """
    twist = geometric_jacobian(q_deg, arm) @ np.deg2rad(np.asarray(qdot_deg_s, dtype=float))
    twist[3:] = np.rad2deg(twist[3:])
    return twist
